image: ../grid-maze-9x12.pgm
resolution: 0.5
origin: [0.0, 0.0, 0.7854]
