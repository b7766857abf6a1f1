"""The frame tracked coordinates are reported in: pixels ↔ µm, y up the screen or down.

A recording is an array of rows and columns; displayed, row 0 is at the top. The tracker
reports positions in µm in one of two frames (x = column · pixel size in both):

``y_axis="up"`` (default)
    ``y = (H − 1 − row) · pixel size``: y points up the displayed image, origin at the
    centre of the bottom-left pixel. (x, y) is then a right-handed frame *as seen on the
    screen*: a cell turning counter-clockwise on the screen has Ω > 0 and a bend that turns
    counter-clockwise on the screen has curvature > 0, the paper's convention (Fig. 1a, a
    cell that "rotates clockwise", is Ω < 0 here).
``y_axis="down"``
    ``y = row · pixel size``: the image array's own frame, origin at the centre of the
    top-left pixel. Seen on the screen this frame is mirrored: a cell turning clockwise on
    the screen has Ω > 0 and every curvature has the opposite sign.

Pixel coordinates here are ``(x, y) = (column, row)`` with integer values at pixel centres.
"""

from __future__ import annotations

import numpy as np

from flagella.errors import ParameterError

__all__ = [
    "Y_AXES",
    "check_y_axis",
    "coordinates_text",
    "direction_to_um",
    "pixel_to_um",
    "signs_text",
    "um_to_pixel",
]

#: Accepted values of ``y_axis``.
Y_AXES = ("up", "down")


def check_y_axis(y_axis: str) -> str:
    """Return ``y_axis`` if it is ``"up"`` or ``"down"``; raise ParameterError otherwise."""
    if y_axis not in Y_AXES:
        raise ParameterError(f"y_axis must be 'up' or 'down', got {y_axis!r}")
    return y_axis


def pixel_to_um(xy_px: np.ndarray, *, pixel_size_um: float, height_px: int,
                y_axis: str = "up") -> np.ndarray:
    """Pixel positions ``(column, row)`` → positions ``(x, y)`` in µm.

    Parameters
    ----------
    xy_px : ndarray, shape (..., 2), px
        ``(column, row)``, sub-pixel, pixel centres at integers.
    pixel_size_um : float
        µm per pixel.
    height_px : int
        Image height H in pixels (rows).
    y_axis : {"up", "down"}
        See the module docstring.

    Returns
    -------
    ndarray, shape (..., 2), µm
    """
    check_y_axis(y_axis)
    xy = np.asarray(xy_px, dtype=float)
    out = xy * float(pixel_size_um)
    if y_axis == "up":
        out[..., 1] = (float(height_px) - 1.0 - xy[..., 1]) * float(pixel_size_um)
    return out


def um_to_pixel(xy_um: np.ndarray, *, pixel_size_um: float, height_px: int,
                y_axis: str = "up") -> np.ndarray:
    """Inverse of :func:`pixel_to_um`: positions in µm → ``(column, row)`` in px."""
    check_y_axis(y_axis)
    xy = np.asarray(xy_um, dtype=float) / float(pixel_size_um)
    if y_axis == "up":
        xy = xy.copy()
        xy[..., 1] = float(height_px) - 1.0 - xy[..., 1]
    return xy


def direction_to_um(u_px: np.ndarray, *, y_axis: str = "up") -> np.ndarray:
    """Direction vectors ``(d column, d row)`` → ``(dx, dy)`` in the µm frame (no scaling)."""
    check_y_axis(y_axis)
    u = np.array(u_px, dtype=float)
    if y_axis == "up":
        u[..., 1] = -u[..., 1]
    return u


def coordinates_text(y_axis: str = "up") -> str:
    """One line stating the frame, for files and summaries."""
    check_y_axis(y_axis)
    if y_axis == "up":
        return ("x = column * pixel_size_um (right), y = (image_height - 1 - row) * "
                "pixel_size_um (up the displayed image); origin at the centre of the "
                "bottom-left pixel")
    return ("x = column * pixel_size_um (right), y = row * pixel_size_um (down the displayed "
            "image: the image array's own frame, mirrored on the screen); origin at the "
            "centre of the top-left pixel")


def signs_text(y_axis: str = "up") -> str:
    """One line saying what positive rotation and curvature mean on the screen."""
    check_y_axis(y_axis)
    if y_axis == "up":
        return ("rotation and curvature as seen on the displayed image: Omega > 0 and "
                "curvature > 0 are counter-clockwise on the screen")
    return ("mirrored frame: Omega > 0 and curvature > 0 are clockwise on the displayed "
            "image (counter-clockwise in the image array's x-right, y-down frame)")
