"""Draw the example grasp photos and write ``annotations.json`` beside them.

Three bottom views of a three-finger grasp, drawn with OpenCV instead of photographed, so they
carry no licence question: the object in brown on a dark background, a dot per finger contact
(red, green, blue) and the centre of mass as a white cross, as ``grasplens`` renders its own
bottom views. The annotation file shows each way of describing an object (a contour polygon, a
mask image, an explicit centre of mass) and both labels; ``grasplens metrics
examples/annotations.json`` measures Q1-Q3 on it. Coordinates are pixels, x to the right and
y down (OpenCV's convention). Run from anywhere: ``python examples/make_annotations.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

HERE = Path(__file__).resolve().parent
SIZE = (240, 320)  # (height, width) px
BACKGROUND = (30, 30, 30)  # BGR
OBJECT = (80, 130, 180)  # BGR, brown
FINGERS = ((40, 40, 220), (40, 180, 40), (230, 80, 30))  # BGR: red, green, blue
WHITE = (255, 255, 255)

#: Each example: contour (k, 2) px, contacts (3, 2) px, label, and how it is annotated.
EXAMPLES = [
    {
        "id": "box_centred",
        "contour": [[100, 60], [220, 60], [220, 180], [100, 180]],
        "contacts": [[100, 90], [220, 90], [160, 180]],
        "label": "success",
        "describe": "contour",
    },
    {
        "id": "disc_one_sided",
        "circle": {"centre": [160, 120], "radius": 70},
        "contacts": [[90, 120], [110, 71], [110, 169]],
        "label": "failure",
        "describe": "mask",
    },
    {
        "id": "l_shape_heavy_end",
        "contour": [[80, 40], [140, 40], [140, 140], [240, 140], [240, 200], [80, 200]],
        "contacts": [[140, 100], [190, 140], [190, 200]],
        "com": [120, 150],
        "label": "failure",
        "describe": "contour",
    },
]


def _object_mask(example: dict) -> np.ndarray:
    """(H, W) uint8: 255 on the object, 0 elsewhere."""
    mask = np.zeros(SIZE, dtype=np.uint8)
    if "circle" in example:
        c = example["circle"]
        cv2.circle(mask, tuple(c["centre"]), c["radius"], 255, thickness=-1)
    else:
        cv2.fillPoly(mask, [np.asarray(example["contour"], dtype=np.int32)], 255)
    return mask


def _centre_of_mass(example: dict, mask: np.ndarray) -> tuple[int, int]:
    if "com" in example:
        return tuple(example["com"])
    m = cv2.moments(mask, binaryImage=True)
    return round(m["m10"] / m["m00"]), round(m["m01"] / m["m00"])


def draw(example: dict) -> tuple[np.ndarray, np.ndarray]:
    """The picture (H, W, 3) uint8 BGR and the object's mask (H, W) uint8 of one example."""
    mask = _object_mask(example)
    image = np.full((*SIZE, 3), BACKGROUND, dtype=np.uint8)
    image[mask > 0] = OBJECT
    x, y = _centre_of_mass(example, mask)
    cv2.line(image, (x - 12, y), (x + 12, y), WHITE, 3)
    cv2.line(image, (x, y - 12), (x, y + 12), WHITE, 3)
    for (cx, cy), colour in zip(example["contacts"], FINGERS, strict=True):
        cv2.circle(image, (cx, cy), 7, colour, thickness=-1, lineType=cv2.LINE_AA)
    return image, mask


def annotation(example: dict) -> dict:
    """The entry of ``annotations.json`` for one example."""
    entry = {"id": example["id"], "image": f"{example['id']}.png", "contacts": example["contacts"]}
    if example["describe"] == "mask":
        entry["mask"] = f"{example['id']}_mask.png"
    else:
        entry["contour"] = example["contour"]
    if "com" in example:
        entry["com"] = example["com"]
    entry["label"] = example["label"]
    return entry


def main(folder: Path = HERE) -> Path:
    """Write the PNGs and ``annotations.json`` into ``folder``; returns the JSON's path."""
    folder.mkdir(parents=True, exist_ok=True)
    for example in EXAMPLES:
        image, mask = draw(example)
        cv2.imwrite(str(folder / f"{example['id']}.png"), image)
        if example["describe"] == "mask":
            cv2.imwrite(str(folder / f"{example['id']}_mask.png"), mask)
    document = {"version": 1, "units": "px", "entries": [annotation(e) for e in EXAMPLES]}
    path = folder / "annotations.json"
    path.write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
    return path


if __name__ == "__main__":
    print(main())
