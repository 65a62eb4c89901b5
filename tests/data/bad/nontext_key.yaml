name: nontext_key
links:
  - {name: b, extras: {[1]: 2}}
bases: [{name: b}]
