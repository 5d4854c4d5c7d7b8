"""Prints one pixel of an EXR as JSON, every channel by name, read with
OpenImageIO's Python module.

    python exr_pixel.py frame.exr X Y
"""
import json
import sys

import OpenImageIO as oiio

path, x, y = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
inp = oiio.ImageInput.open(path)
if inp is None:
    sys.exit(f"{path}: {oiio.geterror()}")
names = list(inp.spec().channelnames)
pixels = inp.read_image(format="float")
inp.close()
print(json.dumps({n: float(pixels[y, x, i]) for i, n in enumerate(names)}))
