# A harder table for perception and grounding (docs/scene-spec.md): ten objects in two
# rows with two stacks (soup on a chocolate bar, yogurt on a noodle cup), back-row objects
# hidden behind front-row ones (cereal behind the coke, sprite behind the beer, cookies
# behind the milk), a dark glass bottle and shiny cans (Kinect dropouts).
format: kejia.scene/1
name: clutter
description: "Ten objects, two stacks, occlusions, dark and specular surfaces; a drink request."
seed: 2
start_ns: 1767225600000000000
objects:
  # front row (nearer the robot), left to right
  - {id: 1, object: coke, position: [0.66, 0.25]}
  - {id: 2, object: chocolate, position: [0.66, 0.10]}
  - {id: 3, object: soup, position: [0.66, 0.10], on: 2}
  - {id: 4, object: beer, position: [0.66, -0.05]}
  - {id: 5, object: milk, position: [0.66, -0.22], yaw_deg: -8}
  # back row
  - {id: 6, object: cereal, position: [0.88, 0.22]}
  - {id: 7, object: noodles, position: [0.88, 0.05]}
  - {id: 8, object: yogurt, position: [0.88, 0.05], on: 7, yaw_deg: 15}
  - {id: 9, object: sprite, position: [0.88, -0.07]}
  - {id: 10, object: cookies, position: [0.88, -0.22]}
dialogue:
  - {time_s: 0.4, speaker: user, text: "I want a drink", confidence: 0.9}
  - {time_s: 1.2, speaker: robot, text: "There are four drinks on the table. Which one do you want?"}
  - {time_s: 2.4, speaker: user, text: "the drink behind the beer", confidence: 0.86}
  - {time_s: 3.2, speaker: robot, text: "Ok, you want the sprite. I will fetch it for you"}
