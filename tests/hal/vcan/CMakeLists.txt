# HIL tests on a real vcan bus in a QEMU VM (filled below)
