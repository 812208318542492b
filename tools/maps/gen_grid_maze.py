#!/usr/bin/env python3
"""Writes a seeded grid maze as a ROS map_server map (YAML + binary PGM) and a MovingAI .map.

The maze has OGBench large's shape (9 x 12 cells of 4 m, walls as whole cells, a wall border)
but its own layout: a depth-first maze on the odd cells, a few extra openings for loops, and
the last free column filled from its neighbours. Deterministic: the random numbers come from a
small xorshift generator with the given seed, not from Python's random (whose algorithms may
change between versions).

  tools/maps/gen_grid_maze.py --seed 2 --out-dir tests/maps --name grid-maze-9x12

writes NAME.yaml, NAME.pgm (0.5 m per pixel, origin (0, 0)), the same image as NAME.png with
NAME-png.yaml, and NAME.map (one character per 4 m cell: read it with a cell size of 4 m).
"""
import argparse
import os
import struct
import zlib

ROWS, COLS = 9, 12          # cells, border included (OGBench large)
CELL_M = 4.0
RESOLUTION_M = 0.5
PIXELS_PER_CELL = int(CELL_M / RESOLUTION_M)
FREE_GREY, WALL_GREY = 254, 0  # what map_saver writes for free and occupied


class XorShift64:
    def __init__(self, seed):
        self.state = (seed * 0x9E3779B97F4A7C15 + 1) & 0xFFFFFFFFFFFFFFFF

    def next(self):
        x = self.state
        x ^= (x << 13) & 0xFFFFFFFFFFFFFFFF
        x ^= x >> 7
        x ^= (x << 17) & 0xFFFFFFFFFFFFFFFF
        self.state = x
        return x

    def below(self, n):
        return self.next() % n


def make_maze(seed):
    rng = XorShift64(seed)
    wall = [[1] * COLS for _ in range(ROWS)]
    # Depth-first carving over the odd cells (rows 1..7, columns 1..9).
    nodes = [(i, j) for i in range(1, ROWS - 1, 2) for j in range(1, COLS - 2, 2)]
    start = nodes[rng.below(len(nodes))]
    wall[start[0]][start[1]] = 0
    stack, seen = [start], {start}
    while stack:
        i, j = stack[-1]
        options = [(i + di, j + dj, di, dj) for di, dj in ((-2, 0), (2, 0), (0, -2), (0, 2))
                   if (i + di, j + dj) in set(nodes) and (i + di, j + dj) not in seen]
        if not options:
            stack.pop()
            continue
        ni, nj, di, dj = options[rng.below(len(options))]
        wall[i + di // 2][j + dj // 2] = 0
        wall[ni][nj] = 0
        seen.add((ni, nj))
        stack.append((ni, nj))
    # Loops: open a few walls between two free cells in a line.
    candidates = [(i, j) for i in range(1, ROWS - 1) for j in range(1, COLS - 2)
                  if wall[i][j] == 1 and ((wall[i - 1][j] == 0 and wall[i + 1][j] == 0 and wall[i][j - 1] == 1
                                           and wall[i][j + 1] == 1) or
                                          (wall[i][j - 1] == 0 and wall[i][j + 1] == 0 and wall[i - 1][j] == 1
                                           and wall[i + 1][j] == 1))]
    for _ in range(3):
        if not candidates:
            break
        i, j = candidates.pop(rng.below(len(candidates)))
        wall[i][j] = 0
    # Column COLS - 2 (next to the border) has no maze nodes: open it beside free odd rows,
    # and between two such openings now and then.
    j = COLS - 2
    for i in range(1, ROWS - 1, 2):
        if wall[i][j - 1] == 0 and rng.below(3) != 0:
            wall[i][j] = 0
    for i in range(2, ROWS - 2, 2):
        if wall[i - 1][j] == 0 and wall[i + 1][j] == 0 and rng.below(2) == 0:
            wall[i][j] = 0
    return wall


def png_grey8(width, height, pixels):
    """An 8-bit greyscale PNG (no filter), written with the standard library only."""
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    rows = b"".join(b"\x00" + bytes(pixels[r * width:(r + 1) * width]) for r in range(height))
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows, 9)) +
            chunk(b"IEND", b""))


def write_outputs(wall, out_dir, name):
    os.makedirs(out_dir, exist_ok=True)
    width, height = COLS * PIXELS_PER_CELL, ROWS * PIXELS_PER_CELL
    pixels = bytearray()
    # Image row 0 is the top: maze row ROWS - 1 (rows grow along y, as in OGBench).
    for py in range(height):
        i = ROWS - 1 - py // PIXELS_PER_CELL
        for px in range(width):
            pixels.append(WALL_GREY if wall[i][px // PIXELS_PER_CELL] else FREE_GREY)
    with open(os.path.join(out_dir, name + ".pgm"), "wb") as f:
        f.write(b"P5\n# %s: seeded grid maze, 0.5 m per pixel\n%d %d\n255\n" % (name.encode(), width, height))
        f.write(bytes(pixels))
    with open(os.path.join(out_dir, name + ".png"), "wb") as f:
        f.write(png_grey8(width, height, pixels))
    for yaml_name, image in ((name + ".yaml", name + ".pgm"), (name + "-png.yaml", name + ".png")):
        with open(os.path.join(out_dir, yaml_name), "w") as f:
            f.write("image: %s\nresolution: %.3f\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n" % (image, RESOLUTION_M))
    with open(os.path.join(out_dir, name + ".map"), "w") as f:
        f.write("type octile\nheight %d\nwidth %d\nmap\n" % (ROWS, COLS))
        for i in range(ROWS - 1, -1, -1):
            f.write("".join("@" if w else "." for w in wall[i]) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=2)
    parser.add_argument("--out-dir", default="tests/maps")
    parser.add_argument("--name", default="grid-maze-9x12")
    args = parser.parse_args()
    wall = make_maze(args.seed)
    write_outputs(wall, args.out_dir, args.name)
    for i in range(ROWS - 1, -1, -1):
        print("".join("#" if w else "." for w in wall[i]))


if __name__ == "__main__":
    main()
