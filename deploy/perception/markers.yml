# Which ArUco marker locates which object (docs/perception.md). The cup and the tray are the
# references of the bundled example (shared/examples/pick_place.json); the box is not part of
# it, so the engine takes it as an obstacle. Every marker lies face up on top of its object:
# the cup (radius 4.5 cm) is centred 4.5 cm below its marker, the tray (radius 6 cm, 3 cm tall)
# 1.5 cm below, the box (an 8 cm cube, bounding radius 7 cm) 4 cm below. Print them with 5 cm
# black squares.
dictionary: DICT_4X4_50
markers:
  - {marker: 7, reference: cup, size: 0.05, radius: 0.045, offset: [0, 0, -0.045, 0, 0, 0, 1]}
  - {marker: 8, reference: tray, size: 0.05, radius: 0.06, offset: [0, 0, -0.015, 0, 0, 0, 1]}
  - {marker: 9, reference: box, size: 0.05, radius: 0.07, offset: [0, 0, -0.04, 0, 0, 0, 1]}
