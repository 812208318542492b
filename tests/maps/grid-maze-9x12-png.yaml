image: grid-maze-9x12.png
resolution: 0.500
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
