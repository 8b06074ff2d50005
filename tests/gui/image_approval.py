"""Compare a rendered picture with its approved image, with a tolerance (numpy on RGBA arrays; no Qt).

A picture passes when it looks like the approved one to a reader: the same size, and

* **pixels**: a pixel differs when each of its channels is farther than :data:`PIXEL_TOLERANCE` (of
  255) from every pixel within :data:`SHIFT_PX` of the same place in the other image, looked at both
  ways (actual against approved and approved against actual). A curve or a glyph moved by one pixel, or
  drawn with slightly different anti-aliasing, therefore matches; a missing curve, legend or label does
  not (where it was, the other image has only background nearby). At most :data:`MAX_DIFFERING_FRACTION`
  of all pixels may differ;
* **structure**: a small local change (one axis label, one tick number) is far below that fraction of a
  whole window, so the differing pixels are also counted per :data:`TILE_PX` × :data:`TILE_PX` tile, after
  a 3 × 3 box blur of both images has removed the isolated pixels that anti-aliasing and font hinting
  change. A tile with more than :data:`MAX_TILE_FRACTION` of its pixels differing is a changed feature;
  no tile may be one.

On failure :func:`assert_image_approved` writes ``<name>.actual.png`` and ``<name>.diff.png`` (the approved
image faded to grey, differing pixels red, changed tiles boxed in blue) into a folder named in the message,
which also says how to approve the new picture: ``VM_STUDIO_APPROVE_IMAGES=1 python -m pytest ...``
rewrites the approved image of every comparison that fails (or is missing). On CI (``CI=true``) approval
is refused, so a changed picture can never pass there unseen.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

#: Folder of the approved images.
APPROVED_DIR = Path(__file__).resolve().parent.parent / "data" / "approved_images"
#: Environment variable that turns failing comparisons into approvals (outside CI).
APPROVE_ENV = "VM_STUDIO_APPROVE_IMAGES"

#: Largest difference (of 255, on any channel) between matching pixels: anti-aliasing and hinting stay
#: below it, a changed colour (one curve colour for another, text on background) is far above it.
PIXEL_TOLERANCE = 40
#: A pixel may match any pixel this far away in the other image (one-pixel shifts of lines and glyphs).
SHIFT_PX = 1
#: Largest fraction of differing pixels in the whole image.
MAX_DIFFERING_FRACTION = 0.005
#: Side of the tiles of the structural check, in pixels (about one glyph and a half at 9 pt).
TILE_PX = 16
#: Largest fraction of differing pixels (after the blur) within any one tile.
MAX_TILE_FRACTION = 0.08


@dataclass(frozen=True)
class Comparison:
    """The outcome of :func:`compare_images`.

    ``differing`` marks the differing pixels (bool, height × width); ``bad_tiles`` the tiles over the
    structural limit (bool, one per tile); ``problems`` says in words why the images do not match (empty
    when they do).
    """

    differing: np.ndarray
    differing_fraction: float
    bad_tiles: np.ndarray
    worst_tile_fraction: float
    problems: tuple[str, ...]

    @property
    def matches(self) -> bool:
        return not self.problems


def read_png(path: str | os.PathLike) -> np.ndarray:
    """The image at ``path`` as an RGBA uint8 array (height × width × 4)."""
    with Image.open(path) as image:
        return np.asarray(image.convert("RGBA"), dtype=np.uint8).copy()


def write_png(path: str | os.PathLike, rgba: np.ndarray) -> None:
    """Write an RGBA (or RGB) uint8 array as a PNG (RGB when fully opaque; maximum lossless compression)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    pixels = np.ascontiguousarray(rgba, dtype=np.uint8)
    if pixels.shape[2] == 4 and bool((pixels[:, :, 3] == 255).all()):
        pixels = np.ascontiguousarray(pixels[:, :, :3])
    Image.fromarray(pixels).save(path, "PNG", optimize=True)


def _as_rgba(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
        raise ValueError(f"expected a uint8 RGB or RGBA array, got {image.dtype} {image.shape}")
    if image.shape[2] == 3:
        alpha = np.full(image.shape[:2] + (1,), 255, dtype=np.uint8)
        image = np.concatenate([image, alpha], axis=2)
    return image


def _box_blur(image: np.ndarray) -> np.ndarray:
    """The mean over each pixel's 3 × 3 neighbourhood (edges replicated), as int16."""
    height, width = image.shape[:2]
    padded = np.pad(image.astype(np.int32), ((1, 1), (1, 1), (0, 0)), mode="edge")
    rows = padded[:, :width] + padded[:, 1 : width + 1] + padded[:, 2:]
    total = rows[:height] + rows[1 : height + 1] + rows[2:]
    return ((total + 4) // 9).astype(np.int16)


def _unmatched(value: np.ndarray, centre: np.ndarray, near: list[np.ndarray], tolerance: int) -> np.ndarray:
    """True for each pixel ``value`` (n × 4) farther than ``tolerance`` (on some channel) from every point
    of the colour segments from ``centre`` (the other image at the same place) to each of ``near`` (its
    neighbours): a picture moved by a fraction of a pixel has its anti-aliased pixels between the colours
    of neighbouring pixels."""
    value = value.astype(np.float32)
    centre = centre.astype(np.float32)
    unmatched = np.abs(value - centre).max(axis=1) > tolerance
    for neighbour in near:
        step = neighbour.astype(np.float32) - centre
        length2 = np.maximum((step * step).sum(axis=1), 1e-6)
        t = np.clip(((value - centre) * step).sum(axis=1) / length2, 0.0, 1.0)
        closest = centre + t[:, None] * step
        unmatched &= np.abs(value - closest).max(axis=1) > tolerance
    return unmatched


def _differing(a: np.ndarray, b: np.ndarray, tolerance: int, shift: int) -> np.ndarray:
    """True where a pixel of ``a`` matches no colour between the pixel of ``b`` at its place and one within
    ``shift`` of it (:func:`_unmatched`), or the other way round (int16 images of the same shape)."""
    differing = np.abs(a - b).max(axis=2) > tolerance  # a match at the same place is a match both ways
    ys, xs = np.nonzero(differing)
    if ys.size == 0 or shift == 0:
        return differing
    pad = ((shift, shift), (shift, shift), (0, 0))
    padded_a, padded_b = np.pad(a, pad, mode="edge"), np.pad(b, pad, mode="edge")
    offsets = [
        (dy, dx) for dy in range(2 * shift + 1) for dx in range(2 * shift + 1) if (dy, dx) != (shift, shift)
    ]
    near_a = [padded_a[ys + dy, xs + dx] for dy, dx in offsets]
    near_b = [padded_b[ys + dy, xs + dx] for dy, dx in offsets]
    here_a, here_b = a[ys, xs], b[ys, xs]
    differing[ys, xs] = _unmatched(here_a, here_b, near_b, tolerance) | _unmatched(
        here_b, here_a, near_a, tolerance
    )
    return differing


def _tile_fractions(mask: np.ndarray, tile: int) -> np.ndarray:
    """The fraction of True pixels in each ``tile`` × ``tile`` tile (partial tiles at the edges count by
    their own area)."""
    height, width = mask.shape
    rows, cols = -(-height // tile), -(-width // tile)
    padded = np.zeros((rows * tile, cols * tile), dtype=np.float64)
    area = np.zeros_like(padded)
    padded[:height, :width] = mask
    area[:height, :width] = 1.0
    counts = padded.reshape(rows, tile, cols, tile).sum(axis=(1, 3))
    areas = area.reshape(rows, tile, cols, tile).sum(axis=(1, 3))
    return counts / areas


def compare_images(
    actual: np.ndarray,
    approved: np.ndarray,
    *,
    pixel_tolerance: int = PIXEL_TOLERANCE,
    shift_px: int = SHIFT_PX,
    max_differing_fraction: float = MAX_DIFFERING_FRACTION,
    tile_px: int = TILE_PX,
    max_tile_fraction: float = MAX_TILE_FRACTION,
) -> Comparison:
    """Compare two uint8 RGB(A) images by the rules of this module (the defaults are its constants)."""
    actual, approved = _as_rgba(actual), _as_rgba(approved)
    if actual.shape != approved.shape:
        (ah, aw), (bh, bw) = actual.shape[:2], approved.shape[:2]
        empty = np.zeros((0, 0), dtype=bool)
        return Comparison(
            empty, 1.0, empty, 1.0, (f"the size changed: {aw} × {ah} px, approved {bw} × {bh} px",)
        )
    if np.array_equal(actual, approved):
        rows, cols = -(-actual.shape[0] // tile_px), -(-actual.shape[1] // tile_px)
        return Comparison(np.zeros(actual.shape[:2], dtype=bool), 0.0, np.zeros((rows, cols), bool), 0.0, ())
    a, b = actual.astype(np.int16), approved.astype(np.int16)
    differing = _differing(a, b, pixel_tolerance, shift_px)
    blurred = _differing(_box_blur(a), _box_blur(b), pixel_tolerance, shift_px)
    fractions = _tile_fractions(blurred, tile_px)
    bad_tiles = fractions > max_tile_fraction
    fraction = float(differing.mean())
    problems = []
    if fraction > max_differing_fraction:
        problems.append(
            f"{fraction:.2%} of the pixels differ by more than {pixel_tolerance}/255 "
            f"(at most {max_differing_fraction:.2%} may)"
        )
    if bad_tiles.any():
        ys, xs = np.nonzero(bad_tiles)
        where = ", ".join(f"({x * tile_px}, {y * tile_px})" for y, x in zip(ys[:5], xs[:5], strict=True))
        more = f" and {len(ys) - 5} more" if len(ys) > 5 else ""
        problems.append(
            f"{len(ys)} tile(s) of {tile_px} × {tile_px} px changed (more than {max_tile_fraction:.0%} of "
            f"their pixels differ after a 3 × 3 blur), top-left corners x, y: {where}{more}"
        )
    worst = float(fractions.max()) if fractions.size else 0.0
    return Comparison(differing, fraction, bad_tiles, worst, tuple(problems))


def diff_image(approved: np.ndarray, comparison: Comparison, tile_px: int = TILE_PX) -> np.ndarray:
    """A picture of the differences: the approved image faded to light grey, differing pixels red and
    the changed tiles boxed in blue (RGB uint8)."""
    rgb = _as_rgba(approved)[:, :, :3].astype(np.float64)
    grey = rgb.mean(axis=2, keepdims=True)
    picture = np.repeat(170.0 + grey / 255.0 * 85.0, 3, axis=2)
    picture[comparison.differing] = (230, 0, 0)
    for ty, tx in zip(*np.nonzero(comparison.bad_tiles), strict=True):
        y0, x0 = ty * tile_px, tx * tile_px
        y1, x1 = min(y0 + tile_px, picture.shape[0]) - 1, min(x0 + tile_px, picture.shape[1]) - 1
        picture[y0 : y1 + 1, [x0, x1]] = (0, 60, 230)
        picture[[y0, y1], x0 : x1 + 1] = (0, 60, 230)
    return picture.round().astype(np.uint8)


def approval_requested() -> bool:
    return os.environ.get(APPROVE_ENV, "") not in ("", "0")


def on_ci() -> bool:
    return os.environ.get("CI", "").lower() == "true"


class ImageMismatchError(AssertionError):
    """A rendered picture does not match its approved image (the message says where to look)."""


def assert_image_approved(
    actual: np.ndarray | str | os.PathLike,
    name: str,
    failure_dir: str | os.PathLike,
    description: str = "",
    approved_dir: str | os.PathLike = APPROVED_DIR,
    **rules,
) -> Comparison:
    """Fail unless ``actual`` (an RGBA array or a PNG file) matches ``<approved_dir>/<name>.png``.

    ``description`` says what a correct picture shows (printed on failure, for whoever approves).
    ``rules`` override the tolerances of :func:`compare_images`. With ``VM_STUDIO_APPROVE_IMAGES=1``
    (refused when ``CI=true``) a missing or mismatching approved image is replaced by ``actual``.
    """
    image = read_png(actual) if isinstance(actual, str | os.PathLike) else _as_rgba(actual)
    approved_path = Path(approved_dir) / f"{name}.png"
    failures = Path(failure_dir)
    if approved_path.is_file():
        approved = read_png(approved_path)
        comparison = compare_images(image, approved, **rules)
        if comparison.matches:
            return comparison
        problems = list(comparison.problems)
    else:
        approved, comparison, problems = None, None, []
    if approval_requested() and not on_ci():
        write_png(approved_path, image)
        print(f"approved {approved_path} (look at it before committing it)")
        return compare_images(image, image, **rules)
    failures.mkdir(parents=True, exist_ok=True)
    actual_path = failures / f"{name}.actual.png"
    write_png(actual_path, image)
    if approved is None:
        lines = [f"the picture {name!r} has no approved image ({approved_path} is missing)"]
    else:
        lines = [f"the picture {name!r} does not match its approved image {approved_path}:"]
        lines += [f"  - {problem}" for problem in problems]
    if description:
        lines.append(f"a correct picture shows: {description}")
    lines.append(f"actual picture: {actual_path}")
    if approved is not None and comparison is not None and comparison.differing.size:
        diff_path = failures / f"{name}.diff.png"
        write_png(diff_path, diff_image(approved, comparison))
        lines.append(f"differences (red pixels, blue tiles): {diff_path}")
    if approval_requested():
        lines.append(f"{APPROVE_ENV} is refused on CI (CI=true): approve on a development machine")
    else:
        test = os.environ.get("PYTEST_CURRENT_TEST", "<this test>").rsplit(" (", 1)[0]
        lines.append(
            f"if the new picture is right, approve it: {APPROVE_ENV}=1 python -m pytest -n 0 '{test}'"
            f" (then look at {approved_path} and commit it)"
        )
    raise ImageMismatchError("\n".join(lines))
