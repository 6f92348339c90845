"""What every figure file must be: a real PNG of a readable size, drawn, with nothing cut off."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image as mpimg
import numpy as np

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_EDGE_PX = 4  # the figures' fixed layouts leave at least this much blank at every edge


def assert_png(path: Path, min_width_px: int = 1000, min_height_px: int = 700) -> None:
    """A PNG that is not a blank canvas and whose edges are blank, so that no title, label or
    legend of the fixed layout runs off the figure."""
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    pixels = mpimg.imread(path)
    height, width = pixels.shape[:2]
    assert width >= min_width_px and height >= min_height_px, (width, height)
    rgb = (pixels[..., :3] * 255).astype(np.uint8)
    packed = rgb.reshape(-1, 3).astype(np.uint32) @ np.array([1 << 16, 1 << 8, 1], np.uint32)
    assert np.unique(packed).size > 50  # drawn content, not a blank canvas
    edges = {
        "top": rgb[:_EDGE_PX],
        "bottom": rgb[-_EDGE_PX:],
        "left": rgb[:, :_EDGE_PX],
        "right": rgb[:, -_EDGE_PX:],
    }
    drawn = [side for side, band in edges.items() if (band < 250).any()]
    assert not drawn, f"{path.name}: something is drawn at the {', '.join(drawn)} edge"
