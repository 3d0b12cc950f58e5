#!/usr/bin/env python3
"""Regenerate every golden file of seamark from OpenCV 4.14 (see tools/oracle/README.md).

Usage: python generate.py [STAGE ...]   (default: all stages, in order)
"""

import sys
import time

from seamark_oracle import boards, bits, contours, corpus, cpu, detect, dictionaries, markers, pose, preprocess, random_images, reads, refine, rig, samples

STAGES = {
    "dictionaries": dictionaries.export,
    "corpus": corpus.export,
    "random_images": random_images.export,
    "detect": detect.export,
    "pose": pose.export,
    "rig": rig.export,
    "refine": refine.export,
    "contours": contours.export,
    "bits": bits.export,
    "preprocess": preprocess.export,
    "samples": samples.export,
    "reads": reads.export,
    "markers": markers.export,
    "boards": boards.export,
}


def main(argv):
    names = argv or list(STAGES)
    unknown = [n for n in names if n not in STAGES]
    if unknown:
        sys.exit(f"unknown stage(s) {unknown}; stages: {', '.join(STAGES)}")
    for name in names:
        t0 = time.time()
        STAGES[name]()
        print(f"oracle: {name} done in {time.time() - t0:.1f} s", file=sys.stderr)
    print(cpu.report(), file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
