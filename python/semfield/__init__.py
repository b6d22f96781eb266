"""semfield: 3D surfaces of SEM specimens from tilt series with a segmented BSE detector.

The C++ library's calls, from Python: read a dataset (its images and coarse depth as
numpy arrays over the library's memory), simulate one with ground truth, import a
microscope's files, make coarse geometry from the images, reconstruct with NFH-SEM (the
same dotted settings as ``semfield reconstruct``) or run the whole workflow from files,
compute the non-neural baselines, look into the trained field (SDF and gradient, rendered
views, meshes at any resolution, the learned detector model), score a result against a
simulation's truth, and draw the report.

Errors in the input arrive as :class:`InputError` (a ``ValueError``) with the message the
command line prints, naming the file or the setting. Long calls release the GIL.

Example::

    import semfield
    data = semfield.read_dataset("demo/terrace")
    result = semfield.reconstruct(data.root, "out", {"train.steps": 500},
                                  callback=lambda p: print(p["step"], p["losses"]["loss"]))
    model = semfield.Model.load("out")
    values = model.sdf([[0.0, 0.0, 1.0]])
"""

from __future__ import annotations

import os
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

# As the command line does (apps/semfield/main.cpp): OpenMP threads that wait sleep instead
# of spinning, which is faster on few cores (bench/README.md "Reconstruction"). libgomp reads this when it loads, so it takes effect
# only if nothing imported before semfield has loaded it; a policy already set is kept.
if "GOMP_SPINCOUNT" not in os.environ:
    os.environ.setdefault("OMP_WAIT_POLICY", "passive")

from . import _semfield
from ._semfield import Camera, Dataset, InputError, View

__all__ = [
    "Camera",
    "Dataset",
    "InputError",
    "Model",
    "View",
    "baseline",
    "coarse",
    "default_settings",
    "evaluate",
    "extract",
    "import_tiffs",
    "measure",
    "read_dataset",
    "reconstruct",
    "report",
    "run",
    "simulate",
]

PathLike = Union[str, "os.PathLike[str]"]


def _integer(value: Any, name: str) -> int:
    # int(1.5) would silently be 1: an argument that counts must be a whole number.
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name}: expected an integer, got {value!r}")
    return int(value)


def _points(points: Any, name: str = "points") -> np.ndarray:
    # reshape(-1, 3) would silently regroup a (3, 4) or (2, 4, 3) array into other points.
    try:
        array = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name}: not an array of numbers ({error})") from None
    if array.shape == (3,):
        array = array.reshape(1, 3)
    elif array.size == 0:
        array = array.reshape(0, 3)
    if array.ndim != 2 or array.shape[1] != 3:
        raise InputError(f"{name}: expected (N, 3) points or one (3,) point, got shape "
                         f"{array.shape}")
    if not np.isfinite(array).all():
        raise InputError(f"{name}: holds a NaN or an infinite coordinate")
    return array


def _region(region: Optional[Sequence[float]]) -> Optional[list[float]]:
    if region is None:
        return None
    try:
        values = np.asarray(region, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InputError(f"region: not six numbers ({error})") from None
    if values.shape != (6,):
        raise InputError("region: needs (xmin, ymin, zmin, xmax, ymax, zmax), got shape "
                         f"{values.shape}")
    if not np.isfinite(values).all():
        raise InputError("region: holds a NaN or an infinite bound")
    return values.tolist()


def _folder(dataset: Union[PathLike, Dataset]) -> str:
    """A dataset's folder, given the folder or a Dataset read from it."""
    return os.fspath(dataset.root if isinstance(dataset, Dataset) else dataset)


def read_dataset(path: PathLike) -> Dataset:
    """Reads and validates a dataset in the NFH-SEM layout (SPEC §2).

    Each view's ``depth``, ``confidence``, ``segments`` (one uint8 image per detector
    segment) and ``se`` are numpy arrays over the dataset's own memory (no copies); they
    stay valid while the dataset or the array is referenced. Writing into them changes this
    object only: :func:`reconstruct` reads the dataset's files. ``camera`` gives K, R, t;
    ``root`` is a ``pathlib.Path``.
    Raises InputError naming the file for missing or corrupt files.
    """
    return _semfield.read_dataset(os.fspath(path))


def simulate(
    output: PathLike,
    specimen: str = "terrace",
    size: Sequence[int] = (256, 192),
    tilt_range: Sequence[float] = (-45.0, 45.0),
    tilt_step: float = 5.0,
    shadow_rays: int = 64,
    se: bool = True,
    seed: int = 1,
    overwrite: bool = False,
    single_axis_stage: bool = False,
    tiff: Optional[str] = None,
    export: Optional[str] = None,
    bse: bool = True,
    views: Optional[str] = None,
) -> dict:
    """Simulates a procedural specimen (terrace, woodpile, pollen, sic, indent, knot,
    mushroom, bridge, wall, plate) with ground truth into ``output`` (SPEC §9), as
    ``semfield simulate`` does; returns the views written and the pixel size in µm.
    ``views`` ("x:-5,x:5", "none:0") replaces the tilt plan; ``bse=False`` writes an
    SE-only acquisition. ``tiff`` ("zeiss", "fei", "tescan", "hitachi", "jeol", with ``single_axis_stage=True`` or views about x) also writes the
    acquisition as that microscope's files into ``output/tiff``, for :func:`import_tiffs`;
    ``export`` ("png", "jpeg", "bmp", likewise) writes it as exports without metadata, with
    the views.csv that gives their tilts and pixel size, into ``output/export``."""
    views_written, pixel = _semfield.simulate(
        os.fspath(output), specimen, _integer(size[0], "size"), _integer(size[1], "size"),
        float(tilt_range[0]), float(tilt_range[1]), float(tilt_step),
        _integer(shadow_rays, "shadow_rays"), bool(se), bool(bse), views or "",
        _integer(seed, "seed"), bool(overwrite), bool(single_axis_stage), tiff or "", export or "")
    return {"views": views_written, "pixel_size_um": pixel, "path": os.fspath(output)}


def import_tiffs(
    folder: PathLike,
    output: PathLike,
    detector: Optional[str] = None,
    azimuths: Sequence[float] = (),
    projection: str = "orthographic",
    views_csv: Optional[PathLike] = None,
    specimen_class: Optional[str] = None,
    name: str = "",
    overwrite: bool = False,
    pixel_units: bool = False,
    tilt: Optional[str] = None,
) -> dict:
    """A microscope's TIFFs (ZEISS, Thermo Fisher/FEI, TESCAN, Hitachi, JEOL metadata;
    ``views.csv`` for what is missing) to a dataset with nominal cameras, as
    ``semfield import`` does (docs/import.md); returns what was read and assumed.
    ``pixel_units``: no pixel size needed, lengths in pixels of the images (``--pixel-units``).
    ``tilt``: the tilts of views whose files record none, "FIRST:STEP:LAST" or "a,b,c" in
    file-name order, or "estimate" to estimate them from the images (``--tilt``)."""
    return _semfield.import_tiffs(
        os.fspath(folder), os.fspath(output), detector or "", [float(a) for a in azimuths],
        projection, os.fspath(views_csv) if views_csv is not None else "", specimen_class or "",
        name, bool(pixel_units), tilt or "", bool(overwrite))


def coarse(
    dataset: Union[PathLike, Dataset],
    output: PathLike,
    *,
    neighbours: int = 5,
    window: int = 7,
    downsample: int = 0,
    max_neighbour_angle: float = 15.0,
    refine_poses: bool = True,
    refine_tilts: bool = False,
    estimate_azimuths: bool = True,
    overwrite: bool = False,
) -> dict:
    """Coarse geometry from a dataset's own images into another dataset folder, as
    ``semfield coarse`` does (docs/coarse.md): every view's depth and confidence by
    multi-view stereo, the poses refined, the segment azimuths estimated (unless the
    dataset's are user-given or ``estimate_azimuths`` is False). Returns coarse.json's
    document (tracks, pose refinement, views, segment azimuths, seconds)."""
    settings = {"neighbours": _integer(neighbours, "neighbours"),
                "window": _integer(window, "window"),
                "downsample": _integer(downsample, "downsample"),
                "max_neighbour_angle": float(max_neighbour_angle),
                "refine_poses": bool(refine_poses), "refine_tilts": bool(refine_tilts),
                "estimate_azimuths": bool(estimate_azimuths)}
    return _semfield.coarse(_folder(dataset), os.fspath(output), settings, bool(overwrite))


def baseline(
    method: str,
    dataset: Union[PathLike, Dataset],
    output: PathLike,
    *,
    voxel_size: float = 0.0,
    truncation: float = 4.0,
    view: int = 0,
    min_signal: float = 0.02,
    max_slope: float = 1.7320508075688772,
    overwrite: bool = False,
) -> dict:
    """A non-neural baseline of SPEC §11 into a result folder, as ``semfield baseline``
    does (docs/baselines.md): ``method`` "tsdf" (the coarse depth fused; ``voxel_size`` in
    scene units, 0 automatic, ``truncation`` in voxels), "se-shading" (that fused surface
    refined by the SE images' shading, the defaults of ``semfield baseline se-shading``) or
    "photometric" (single-view BSE photometric stereo of the 1-based ``view``, 0: the top
    view). Returns baseline.json's
    document; :func:`evaluate` and :func:`report` read the folder like a reconstruction's."""
    return _semfield.baseline(method, _folder(dataset), os.fspath(output), float(voxel_size),
                              float(truncation), _integer(view, "view"), float(min_signal), float(max_slope),
                              bool(overwrite))


def _overrides(settings: Optional[Mapping[str, Any]], keywords: Mapping[str, Any]) -> list[str]:
    """Dotted settings as the CLI's key=value list: a mapping {"train.steps": 500} and
    keywords with "__" for the dot (train__steps=500)."""
    merged: dict[str, Any] = dict(settings or {})
    for key, value in keywords.items():
        merged[key.replace("__", ".")] = value
    out = []
    for key, value in merged.items():
        if isinstance(value, bool):
            value = "true" if value else "false"
        out.append(f"{key}={value}")
    return out


def reconstruct(
    dataset: Union[PathLike, Dataset],
    output: PathLike,
    settings: Optional[Mapping[str, Any]] = None,
    *,
    config: Optional[PathLike] = None,
    callback: Optional[Callable[[dict], Any]] = None,
    resume: bool = False,
    overwrite: bool = False,
    report: bool = True,
    **keywords: Any,
) -> dict:
    """Reconstructs ``dataset`` into ``output`` with NFH-SEM (SPEC §5–§8), as
    ``semfield reconstruct`` does, and writes the report after a finished run.

    Settings are the CLI's dotted keys (docs/reconstruction.md), as a mapping
    ``{"render.target_samples": 16384}`` or as keywords with ``__`` for the dot
    (``train__steps=500``); ``config`` names a YAML file applied first.

    ``callback(progress)`` is called every ``train.log_every`` steps with a dict: step,
    total_steps, losses (dict), s, elapsed_seconds, eta_seconds, samples_per_second. If it
    returns True the run stops with a checkpoint (``resume=True`` continues it to the same
    result, bit for bit). Ctrl-C (KeyboardInterrupt) stops it the same way and is then
    raised. Returns a summary dict: finished, stopped_in, start_step, steps, total_steps,
    samples, training_seconds, seconds, triangles, brief, and output, mesh, report as
    ``pathlib.Path`` (None where not written).
    """
    return _semfield.reconstruct(
        _folder(dataset), os.fspath(output), _overrides(settings, keywords),
        os.fspath(config) if config is not None else "", callback, bool(resume),
        bool(overwrite), bool(report))


def run(
    files: PathLike,
    output: PathLike,
    settings: Optional[Mapping[str, Any]] = None,
    *,
    config: Optional[PathLike] = None,
    callback: Optional[Callable[[dict], Any]] = None,
    overwrite: bool = False,
    report: bool = True,
    detector: Optional[str] = None,
    azimuths: Sequence[float] = (),
    projection: str = "orthographic",
    views_csv: Optional[PathLike] = None,
    specimen_class: Optional[str] = None,
    name: str = "",
    pixel_units: bool = False,
    tilt: Optional[str] = None,
    coarse: Optional[Mapping[str, Any]] = None,
    **keywords: Any,
) -> dict:
    """A microscope's files to a mesh, as ``semfield run`` does: import (``output/import``;
    the keywords of :func:`import_tiffs`),
    coarse geometry (``output/dataset``; ``coarse``: the keywords of :func:`coarse` as a
    mapping, e.g. {"downsample": 1}), reconstruction (``output/reconstruction``, the
    settings as for :func:`reconstruct`) and its report. The same call again continues where
    the last one stopped; other files or settings are refused, naming what differs, unless
    ``overwrite``.

    ``callback`` gets the reconstruction's progress dicts (as :func:`reconstruct`'s) and, as
    each stage starts or is found done, {"stage": "import" | "coarse" | "reconstruct",
    "done_seconds": None or the earlier call's seconds}; True from it stops the
    reconstruction with a checkpoint, as Ctrl-C does (then KeyboardInterrupt). Returns
    finished, continued, import, dataset, output (the result folder), mesh, report (paths,
    None where not written) and reconstruction (:func:`reconstruct`'s summary, None when an
    earlier call did it)."""
    return _semfield.run(
        os.fspath(files), os.fspath(output), _overrides(settings, keywords),
        os.fspath(config) if config is not None else "", callback, bool(overwrite),
        bool(report), detector or "", [float(a) for a in azimuths], projection,
        os.fspath(views_csv) if views_csv is not None else "", specimen_class or "", name,
        bool(pixel_units), tilt or "", dict(coarse or {}))


def extract(result: PathLike, resolution: int = 0, region: Optional[Sequence[float]] = None,
            output: Optional[PathLike] = None, overwrite: bool = False) -> dict:
    """A reconstruction's surface again from its checkpoint, as ``semfield extract`` does:
    at ``resolution`` samples along the box's longest axis (the run's own if 0), inside
    ``region`` = (xmin, ymin, zmin, xmax, ymax, zmax) in µm if given, into ``output``
    (default ``result/extract_N``): mesh.ply and mesh.obj in scene units, mesh_um.* in µm.
    ``output`` may not be the result, its dataset or a folder inside them; ``overwrite``
    replaces meshes there that no extract wrote.
    Returns output, mesh, resolution, step, triangles, components_kept, components."""
    return _semfield.extract(os.fspath(result), _integer(resolution, "resolution"),
                             _region(region), os.fspath(output) if output is not None else "",
                             bool(overwrite))


def default_settings(specimen: str = "other") -> str:
    """Every setting with its default for a specimen class (TPL, pollen, SiC, other), as
    the YAML that a run writes as config.yaml."""
    return _semfield.default_settings(specimen)


def evaluate(
    result: PathLike,
    truth: PathLike,
    mesh: Optional[str] = None,
    samples: int = 200000,
    fscore_threshold: float = 0.5,
    align: bool = False,
) -> dict:
    """Scores a result folder against a simulated dataset's truth (SPEC §10), as
    ``semfield eval`` does (without writing metrics.json): Chamfer, accuracy, completeness
    (µm), F-score at ``fscore_threshold`` µm, normal errors, E_BSE, S_shadow, and a
    one-line summary; ``mesh`` names a mesh inside the result (None: its mesh.ply)."""
    return _semfield.evaluate(os.fspath(result), os.fspath(truth), mesh or "", _integer(samples, "samples"),
                              float(fscore_threshold), bool(align))


def _nesting_index(value: Union[None, str, float], name: str) -> Optional[float]:
    if value is None or value == "auto":
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise InputError(f"{name}: expected a length in µm ≥ 0 (0: no filter) or 'auto', got "
                         f"{value!r}")
    return float(value)


def _coordinates(values: Optional[Sequence[float]], name: str) -> list[float]:
    if values is None:
        return []
    try:
        array = np.asarray(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name}: not a sequence of numbers ({error})") from None
    return array.tolist()


def measure(
    result: PathLike,
    view: int = 0,
    rectangle: Optional[Sequence[float]] = None,
    polygon: Optional[Sequence[float]] = None,
    form: str = "plane",
    lambda_s: Union[None, str, float] = "auto",
    lambda_c: Union[None, str, float] = "auto",
    threshold: float = 0.2,
    mesh: Optional[str] = None,
    name: str = "surface",
    truth: Optional[PathLike] = None,
    filter: str = "gaussian",
) -> dict:
    """The ISO 25178-2 areal parameters of a result's height map (``semfield measure``):
    the top view's map unless ``view`` (1-based) says otherwise, over the whole map or a
    ``rectangle`` (x0, y0, x1, y1) or ``polygon`` (x1, y1, x2, y2, …) in µm from the map's
    top-left corner; F-operator ``form`` (none, plane, quadratic), Gaussian S- and L-filter
    nesting indices ``lambda_s``, ``lambda_c`` in µm (0: none; "auto": the defaults of
    docs/outputs.md), ``filter`` (of both) "gaussian" (ISO 16610-61) or "regression" (second
    order, which follows curved form to the area's edges and holes), ``threshold`` the s of Sal and Str; ``truth``, a simulated dataset in
    the result's frame, has its truth measured beside it (each parameter's "truth"). Returns what
    ``measurements/NAME.json`` holds (each parameter's value, unit and meaning; the filters
    and area), its files, and ``heights``, the scale-limited surface as an (H, W) array over
    the area's bounding box (NaN outside the area and where there is no surface)."""
    return _semfield.measure(os.fspath(result), _integer(view, "view"), mesh or "",
                             _coordinates(rectangle, "rectangle"),
                             _coordinates(polygon, "polygon"), str(form),
                             _nesting_index(lambda_s, "lambda_s"),
                             _nesting_index(lambda_c, "lambda_c"), float(threshold), str(name),
                             os.fspath(truth) if truth is not None else "", str(filter))


def report(result: PathLike, views: Iterable[int] = (),
           compare: Iterable[PathLike] = ()) -> str:
    """Draws ``result``'s figures and HTML report again (``semfield report``); returns the
    page's path."""
    return os.fspath(_semfield.report(os.fspath(result), [_integer(v, "views") for v in views],
                                      [os.fspath(c) for c in compare]))


class Model:
    """A reconstruction's trained field, from its folder's newest complete checkpoint.

    Points and lengths are in scene units (the dataset's frame; µm = scene units ×
    ``um_per_unit`` of its manifest).
    """

    def __init__(self, trained: "_semfield.TrainedModel") -> None:
        self._trained = trained

    @classmethod
    def load(cls, output: PathLike) -> "Model":
        """Loads the result folder ``output`` (the dataset it names must be unchanged)."""
        return cls(_semfield.TrainedModel.load(os.fspath(output)))

    @property
    def step(self) -> int:
        """The training step of the checkpoint."""
        return self._trained.step

    @property
    def dataset(self) -> Dataset:
        """The dataset the result was made from."""
        return self._trained.dataset

    @property
    def detector(self) -> dict:
        """The learned detector model Φ̂: c, d, e per segment, p₁..p₄, segment azimuths."""
        return self._trained.detector

    def sdf(self, points: Any) -> np.ndarray:
        """The signed distance at (N, 3) points: (N,), negative inside the specimen."""
        return self._trained.sdf(_points(points))

    def sdf_and_gradient(self, points: Any) -> tuple[np.ndarray, np.ndarray]:
        """The signed distance (N,) and its gradient (N, 3) at (N, 3) points."""
        return self._trained.sdf_and_gradient(_points(points))

    def render_view(self, view: int, stride: int = 1) -> dict:
        """View ``view``'s (1-based, as the files number them) maps at every ``stride``-th
        pixel: depth (z-depth, NaN where no surface), opacity, normal (H, W, 3),
        bse_predicted, psi (ψ̂ = |F − b|) and mask (K, H, W), as views/NNN.npz holds them."""
        return self._trained.render_view(_integer(view, "view"), _integer(stride, "stride"))

    def extract_mesh(self, resolution: int = 0,
                     region: Optional[Sequence[float]] = None) -> tuple[np.ndarray, np.ndarray]:
        """The zero level set at ``resolution`` samples along the box's longest axis (the
        run's own if 0), inside ``region`` = (xmin, ymin, zmin, xmax, ymax, zmax) if given:
        vertices (V, 3) float64 and triangles (T, 3) int32, scene units."""
        return self._trained.extract_mesh(_integer(resolution, "resolution"), _region(region))
