# The clutter colours (RGB in [0, 1]), the one home of the palette: the varied world's distractor
# objects (world.randomize.clutter.colours, composed by conf/world/sim.yaml) and the ones pasted onto
# training frames (data.augment.distractors.colours, composed by conf/data/default.yaml) draw from it.
# red, blue, green, yellow caps; black cable; steel; brass; white eraser
colours:
  - [0.80, 0.12, 0.10]
  - [0.12, 0.30, 0.80]
  - [0.15, 0.60, 0.20]
  - [0.90, 0.78, 0.12]
  - [0.05, 0.05, 0.06]
  - [0.62, 0.62, 0.64]
  - [0.72, 0.56, 0.26]
  - [0.92, 0.92, 0.90]
