image: ../grid-maze-9x12.pgm
resolution: 0.5
origin: [0.0, 0.0, 0.0]
occupied_thresh: 0.2
free_thresh: 0.6
