"""Opens a PNG with Pillow and prints its size, mode and the spread of its row
means against that of its column means (bands across the rows show as a larger
row spread)."""
import json, sys
import numpy as np
from PIL import Image

im = Image.open(sys.argv[1])
im.load()
a = np.asarray(im.convert("RGB"), dtype=float).mean(axis=2)
print(json.dumps({
    "size": im.size, "mode": im.mode, "format": im.format,
    "row_spread": float(a.mean(axis=1).std()),
    "col_spread": float(a.mean(axis=0).std()),
    "distinct": int(len(np.unique(a))),
}))
