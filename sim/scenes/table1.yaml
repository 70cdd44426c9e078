# The paper's Table 1 scene with the dialogue of its Table 3 (docs/scene-spec.md).
#
# Front row (nearer the robot), left to right from the robot's view (left = larger y):
# 5 pretz, 6 water, 7 barbecue chip, 8 mushroom sauce. Back row, offset half a slot:
# 1 amsa, 2 ice tea standing on 3 porridge, 4 acid milk. Slots are 0.13 m wide and the
# rows 0.20 m apart, so neighbouring objects of the two rows overlap laterally and
# objects of one row overlap in depth: with the gated Eq. 2 of
# pipeline/perception/relations.py the ground truth gives exactly recordings/table1_kb.json.
format: kejia.scene/1
name: table1
description: "The paper's Table 1: eight objects, ice tea on porridge; Table 3 dialogue."
seed: 1
start_ns: 1767225600000000000
table: {center: [0.80, 0.0], size: [0.60, 1.00], height: 0.75}
objects:
  - {id: 1, object: amsa, position: [0.88, 0.13]}
  - {id: 2, object: ice tea, position: [0.88, 0.0], on: 3}
  - {id: 3, object: porridge, position: [0.88, 0.0]}
  - {id: 4, object: acid milk, position: [0.88, -0.13]}
  - {id: 5, object: pretz, position: [0.68, 0.195]}
  - {id: 6, object: water, position: [0.68, 0.065]}
  - {id: 7, object: barbecue chip, position: [0.68, -0.065]}
  - {id: 8, object: mushroom sauce, position: [0.68, -0.195]}
dialogue:
  - {time_s: 0.3, speaker: user, text: "Tell me what objects are on the table?", confidence: 0.92}
  - {time_s: 1.0, speaker: robot, text: "There are eight objects on the table. Which one do you want?"}
  - {time_s: 1.8, speaker: user, text: "I want food", confidence: 0.95}
  - {time_s: 2.5, speaker: robot, text: "Ok, there are two kinds of food on the table"}
  - {time_s: 3.3, speaker: user, text: "The food is below a box", confidence: 0.89}
  - {time_s: 4.0, speaker: robot, text: "Ok, you want the porridge. I will fetch it for you"}
