just a sentence, not a robot
