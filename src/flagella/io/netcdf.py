"""NetCDF-4 files written through h5netcdf directly: the file xarray's
``Dataset.to_netcdf(path, engine="h5netcdf")`` writes, without xarray's writer.

xarray's writer imports dask and dask.distributed whenever dask is installed (to choose a
lock for a scheduler), 0.6–0.9 CPU-s on every ``flagella analyze``: longer than the
analysis of 2,000 frames. The datasets written here are plain (numpy arrays, no dask, no
times, no compression), so their encoding is short: dimension coordinates and dimensions
without one as netCDF dimensions, the non-dimension coordinates named in each variable's
``coordinates`` attribute (and those no variable names in the file's), NaN as the
``_FillValue`` of floating-point variables, strings as variable-length UTF-8. Read back
with xarray, the file is identical to xarray's own (``tests/io/test_netcdf.py``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flagella.io.atomic import atomic_path

__all__ = ["write_netcdf"]


def write_netcdf(path: str | os.PathLike, data_vars: dict, coords: dict, attrs: dict,
                 ) -> Path:
    """Write a dataset given as xarray's ``(dims, values, attrs)`` tuples, atomically.

    Parameters
    ----------
    path : path-like
        The ``.nc`` file.
    data_vars, coords : dict of name -> (dims, values, attrs)
        As ``xarray.Dataset(data_vars, coords=coords)`` takes them (``dims`` a name or a
        tuple of names; a coordinate named as its only dimension is that dimension's).
    attrs : dict
        The file's attributes.

    Returns
    -------
    Path
    """
    import h5netcdf

    data_vars = {k: _parts(v) for k, v in data_vars.items()}
    coords = {k: _parts(v) for k, v in coords.items()}
    sizes = _dimension_sizes({**data_vars, **coords})
    non_dim = [k for k, (dims, _, _) in coords.items() if dims != (k,)]
    named = _coordinates_attributes(coords, data_vars, non_dim)
    path = Path(path)
    with atomic_path(path, suffix=".nc") as tmp, h5netcdf.File(tmp, "w") as f:
        f.dimensions = sizes
        for name, parts in (*coords.items(), *data_vars.items()):
            _variable(f, name, parts, named.get(name))
        unnamed = sorted(set(non_dim) - {c for v in named.values() for c in v.split()})
        for k, v in attrs.items():
            f.attrs[k] = v
        if unnamed:
            f.attrs["coordinates"] = " ".join(unnamed)
    return path


def _parts(v) -> tuple[tuple[str, ...], np.ndarray, dict]:
    dims, values, *rest = v
    dims = (dims,) if isinstance(dims, str) else tuple(dims)
    return dims, np.asarray(values), dict(rest[0]) if rest else {}


def _dimension_sizes(variables: dict) -> dict[str, int]:
    """Each dimension's length, in the order first met (xarray's: data variables first,
    then coordinates; the order of the netCDF dimension ids)."""
    sizes: dict[str, int] = {}
    for name, (dims, values, _) in variables.items():
        if len(dims) != values.ndim:
            raise ValueError(f"{name}: {len(dims)} dimensions named for an array of "
                             f"shape {values.shape}")
        for d, n in zip(dims, values.shape, strict=True):
            if sizes.setdefault(d, n) != n:
                raise ValueError(f"{name}: dimension {d!r} of length {n}, elsewhere "
                                 f"{sizes[d]}")
    return sizes


def _coordinates_attributes(coords: dict, data_vars: dict, non_dim: list[str]) -> dict:
    """Each variable's ``coordinates`` attribute, as xarray writes it: the non-dimension
    coordinates whose dimensions are among the variable's, sorted by name."""
    out = {}
    for name, (dims, _, _) in {**coords, **data_vars}.items():
        if name in non_dim or name in dims:
            continue
        mine = sorted(c for c in non_dim if set(coords[c][0]) <= set(dims))
        if mine:
            out[name] = " ".join(mine)
    return out


def _variable(f, name: str, parts, coordinates: str | None) -> None:
    import h5py

    dims, values, vattrs = parts
    if values.dtype == object or values.dtype.kind == "U":
        var = f.create_variable(name, dims, dtype=h5py.string_dtype())
        var[...] = values.astype(str).astype(object)
    else:
        if values.dtype == bool:
            raise ValueError(f"{name}: boolean arrays are written as int8 (xarray's "
                             "encoding adds a dtype attribute): convert it first")
        fill = np.nan if np.issubdtype(values.dtype, np.floating) else None
        var = f.create_variable(name, dims, dtype=values.dtype, data=values, fillvalue=fill)
    for k, v in vattrs.items():
        var.attrs[k] = v
    if coordinates:
        var.attrs["coordinates"] = coordinates
