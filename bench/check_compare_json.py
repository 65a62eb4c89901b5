"""Reads klimt-compare --json on stdin: it must parse, and hold the rows of a validated run."""
import json
import sys

rows = json.load(sys.stdin)
metrics = {r["metric"] for r in rows}
expected = {"fk", "fk_all_frames", "jacobian", "rnea", "mass_matrix", "forward_dynamics", "ik", "step"}
missing = expected - metrics
assert not missing, f"rows missing: {sorted(missing)}"
for r in rows:
    assert r["klimt_ns"] > 0 and r["peer_ns"] >= 0, r
    assert abs(r["speedup"] - r["peer_ns"] / r["klimt_ns"]) < 1e-3 * max(1.0, r["speedup"]), r
step = next(r for r in rows if r["metric"] == "step")
assert step["end_state_difference"] <= 1e-12, step
ptp = [r for r in rows if r["metric"] == "sim_ptp"]
assert ptp, "no sim_ptp row"
if ptp[0]["peer_ns"] > 0:  # built with MuJoCo: the checks' figures are in the row
    for key in ("klimt_max_tracking_error_rad", "peer_max_tracking_error_rad", "end_state_difference_rad",
                "klimt_end_energy_j", "peer_end_energy_j", "peer_mass_matrix_difference"):
        assert key in ptp[0], f"sim_ptp lacks {key}"
    assert ptp[0]["end_state_difference_rad"] < 1e-3, ptp[0]
print(f"{len(rows)} rows parse; step and sim_ptp peers validated")
