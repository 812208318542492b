image: ../grid-maze-9x12.pgm
resolution: .nan
origin: [0.0, 0.0, 0.0]
