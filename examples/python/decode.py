"""Decode a codes CSV with a model folder, printing the CSV `synergy decode` prints.

    python3 examples/python/decode.py MODEL_DIR CODES.csv
"""

import sys

from synergy_model import Model, read_codes


def main(argv):
    if len(argv) != 3:
        sys.exit(f"usage: {argv[0]} MODEL_DIR CODES.csv")
    model = Model(argv[1])
    objects, grasps, z = read_codes(argv[2])
    x = model.decode(z, objects)
    head = ["object"] + (["grasp"] if grasps is not None else []) + model.joints
    print(",".join(head))
    for i, row in enumerate(x):
        cells = [str(objects[i])] + ([str(grasps[i])] if grasps is not None else [])
        print(",".join(cells + [repr(float(v)) for v in row]))


if __name__ == "__main__":
    main(sys.argv)
