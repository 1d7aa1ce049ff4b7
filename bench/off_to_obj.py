#!/usr/bin/env python3
"""off_to_obj.py IN.off OUT.obj — an OFF polygon mesh as a Wavefront OBJ.

Embree's viewer reads OBJ but not OFF; the bench gives rtrt and the viewer
the same OBJ so both see the same vertices and faces in the same order."""
import sys


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: off_to_obj.py IN.off OUT.obj")
    words = []
    with open(sys.argv[1]) as f:
        for line in f:
            words += line.split("#", 1)[0].split()
    if not words or words[0] != "OFF":
        sys.exit(f"{sys.argv[1]}: not an OFF file")
    nv, nf = int(words[1]), int(words[2])
    i = 4
    with open(sys.argv[2], "w") as out:
        for _ in range(nv):
            out.write("v %s %s %s\n" % tuple(words[i:i + 3]))
            i += 3
        for _ in range(nf):
            n = int(words[i])
            out.write("f " + " ".join(str(int(v) + 1) for v in words[i + 1:i + 1 + n]) + "\n")
            i += 1 + n


if __name__ == "__main__":
    main()
