"""Image metrics over an object's pixels: ``shadowless compare IMAGE REFERENCE``.

    compare_images(image, reference, background=(0, 0, 0)) -> dict
    compare_files(image_path, reference_path, background=(0, 0, 0)) -> dict

Both images are RGB or RGBA in [0, 1] (PNG values / 255, EXR as stored), of the same
size. The metrics cover only the **object pixels**: the union of the two images' object
sets, where an image with alpha (EXR from ``shadowless render --exr``, RGBA PNG) has
its object where alpha > 0 (the ray met opacity), and one without alpha (the RGB PNG
``shadowless render`` writes) where its RGB differs from the background colour
(exactly, after 8-bit rounding of the background for PNG: every rendered pixel that
is not background shows some object). Background pixels, equal in both images, would
only dilute the figures.

- ``rmse``: sqrt of the mean squared difference over the object pixels' R, G and B;
- ``psnr``: ``skimage.metrics.peak_signal_noise_ratio`` of those values, data range 1
  (dB; infinite for identical images: ``inf`` here, ``null`` in the JSON that
  ``--stats`` writes, which has no infinity, with ``identical`` true);
- ``ssim``: the mean over the object pixels (and R, G, B) of the local SSIM map of
  ``skimage.metrics.structural_similarity`` (data range 1, its default 7 x 7 uniform
  window, smaller for images under 7 pixels; computed on the whole images, so a
  window at the object's rim sees its background too);
- ``pixels`` (object pixels), ``pixels_total``, ``max_abs_diff``, ``mean_abs_diff``,
  ``mask`` (how each image's object set was found: ``alpha`` or ``background``).
"""

import math

import numpy as np

__all__ = ["compare_images", "compare_files", "CompareError"]


class CompareError(ValueError):
    """Inputs that cannot be compared: one line naming them."""


def _rgb_and_object(image, has_alpha, background, eight_bit, what):
    a = np.asarray(image, dtype=np.float64)
    if a.ndim != 3 or a.shape[2] not in (3, 4) or a.shape[0] < 1 or a.shape[1] < 1:
        raise CompareError(f"{what} must have shape (height, width, 3 or 4), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise CompareError(f"{what} has NaN or infinite values")
    rgb = a[..., :3]
    if has_alpha and a.shape[2] == 4:
        return rgb, a[..., 3] > 0.0, "alpha"
    bg = np.asarray(background, dtype=np.float64)
    if eight_bit:
        bg = np.rint(bg * 255.0) / 255.0
    return rgb, np.any(np.abs(rgb - bg) > 1e-7, axis=2), "background"


def compare_images(image, reference, background=(0.0, 0.0, 0.0), *, image_alpha=None,
                   reference_alpha=None, eight_bit=(False, False), names=("image", "reference")):
    """RMSE, PSNR and SSIM of `image` against `reference` over the object pixels.

    image, reference: (h, w, 3) or (h, w, 4) arrays in [0, 1], top row first.
    background: the RGB the renderer composited over (where an image has no alpha).
    image_alpha, reference_alpha: whether the 4th channel is alpha (default: when there is
    one). eight_bit: per image, whether it was quantised to 8 bits (the background is then
    compared after the same rounding). Raises CompareError for different sizes or no object
    pixels. Returns the dict described in the module's documentation.
    """
    from skimage.metrics import peak_signal_noise_ratio, structural_similarity

    ia = np.asarray(image)
    ra = np.asarray(reference)
    a, mask_a, how_a = _rgb_and_object(
        ia, ia.ndim == 3 and ia.shape[2] == 4 if image_alpha is None else image_alpha,
        background, eight_bit[0], names[0])
    b, mask_b, how_b = _rgb_and_object(
        ra, ra.ndim == 3 and ra.shape[2] == 4 if reference_alpha is None else reference_alpha,
        background, eight_bit[1], names[1])
    if a.shape != b.shape:
        raise CompareError(f"{names[0]} is {a.shape[1]}x{a.shape[0]} pixels, {names[1]} "
                           f"{b.shape[1]}x{b.shape[0]}: the sizes differ")
    mask = mask_a | mask_b
    count = int(mask.sum())
    if count == 0:
        raise CompareError(f"no object pixels: {names[0]} and {names[1]} are background everywhere "
                           f"(alpha 0, or RGB equal to the background {tuple(background)})")
    da, db = a[mask], b[mask]
    diff = da - db
    mse = float(np.mean(diff * diff))
    with np.errstate(divide="ignore"):
        psnr = float(peak_signal_noise_ratio(db, da, data_range=1.0))
    h, w = a.shape[:2]
    win = min(7, h if h % 2 else h - 1, w if w % 2 else w - 1)
    if win < 3:
        raise CompareError(f"{names[0]} is {w}x{h} pixels: SSIM needs at least 3x3")
    _, ssim_map = structural_similarity(a, b, win_size=win, data_range=1.0, channel_axis=2, full=True)
    ssim = float(np.mean(ssim_map[mask]))
    return dict(
        rmse=math.sqrt(mse),
        psnr=psnr,
        ssim=ssim,
        mse=mse,
        identical=mse == 0.0,
        max_abs_diff=float(np.max(np.abs(diff))),
        mean_abs_diff=float(np.mean(np.abs(diff))),
        pixels=count,
        pixels_total=int(h * w),
        mask=dict(image=how_a, reference=how_b),
        ssim_window=win,
        data_range=1.0,
    )


def compare_files(image_path, reference_path, background=(0.0, 0.0, 0.0)):
    """compare_images on two PNG or EXR files (shadowless.io.read_image); adds their paths."""
    from . import io as sio

    a, alpha_a = sio.read_image(image_path)
    b, alpha_b = sio.read_image(reference_path)
    png = tuple(str(p).lower().endswith(".png") for p in (image_path, reference_path))
    result = compare_images(a, b, background, image_alpha=alpha_a, reference_alpha=alpha_b,
                            eight_bit=png, names=(str(image_path), str(reference_path)))
    result.update(image=str(image_path), reference=str(reference_path))
    return result
