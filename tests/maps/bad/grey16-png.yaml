image: grey16.png
resolution: 0.5
origin: [0.0, 0.0, 0.0]
