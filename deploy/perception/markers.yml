# Which ArUco marker locates which reference of the bundled example (shared/examples/
# pick_place.json), see docs/perception.md. Both markers lie face up on top of their object:
# the cup (radius 4.5 cm) is centred 4.5 cm below its marker, the tray (radius 6 cm, 3 cm tall)
# 1.5 cm below. Print them with 5 cm black squares.
dictionary: DICT_4X4_50
markers:
  - {marker: 7, reference: cup, size: 0.05, radius: 0.045, offset: [0, 0, -0.045, 0, 0, 0, 1]}
  - {marker: 8, reference: tray, size: 0.05, radius: 0.06, offset: [0, 0, -0.015, 0, 0, 0, 1]}
