# A transfer domain (issue 14): office objects on a desk. Nouns and categories only:
# the lexicon gets one noun entry per category and per object name (with its plural),
# the KBs are generated on a grid of positions (annotate/domains.py), nothing here
# assumes a table top or the kitchen object set.
format: kejia.domain/1
name: office
categories: [stationery, device, container, paper, tool]
objects:
  stapler: [tool]
  scissors: [tool]
  pen: [stationery]
  pencil: [stationery]
  marker: [stationery]
  eraser: [stationery]
  notebook: [paper]
  envelope: [paper]
  folder: [paper, container]
  mouse: [device]
  keyboard: [device]
  phone: [device]
  calculator: [device]
  mug: [container]
  pencil case: [container, stationery]
  tape dispenser: [tool]
