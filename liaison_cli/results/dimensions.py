"""HDF5 dimension scales: every axis of every dataset is a named dimension, so that netCDF-4
readers (xarray with ``engine="h5netcdf"``) show ``(run, time, state)`` and no ``phony_dim_N``.

The netCDF-4 model, which h5netcdf and netCDF-C read: a dimension is a dimension-scale
dataset named after the axis, in the dataset's own group. A 1-D dataset named after its own
axis (``truth/spacecraft``, ``observability/tracking/day``) is that axis' scale itself, a
coordinate variable; any other axis gets a scale that holds no data (its ``NAME`` attribute
says "This is a netCDF dimension but not a netCDF variable", as netCDF-C writes it; HDF5
allocates no storage for it; its ``units`` is ``"1"``, as every dataset has units). The axis
names come from each dataset's ``axes`` attribute, that is from
:data:`liaison_cli.results.layout.LAYOUT`.
"""

from __future__ import annotations

import h5py

from liaison_cli.results.reading import text

#: netCDF-4's NAME of a dimension scale that is not a variable (netCDF-C, nc4hdf.c).
NOT_A_VARIABLE = "This is a netCDF dimension but not a netCDF variable."
#: The attributes HDF5 keeps the scale attachments in (object references).
_ATTACHMENT_ATTRS = ("DIMENSION_LIST", "REFERENCE_LIST")


def is_dimension_only(dataset: h5py.Dataset) -> bool:
    """Return True if ``dataset`` is a dimension scale that holds no data (not a variable)."""
    if text(dataset.attrs.get("CLASS", b"")) != "DIMENSION_SCALE":
        return False
    return NOT_A_VARIABLE in text(dataset.attrs.get("NAME", b""))


def attach_dimension_scales(group: h5py.Group, *, relink: bool = False) -> None:
    """Give every axis of every dataset below ``group`` its dimension scale.

    Parameters
    ----------
    group : h5py.Group
        A campaign's group (or one of its top groups); datasets without an ``axes``
        attribute, and scalars, are left alone.
    relink : bool
        First remove every attachment below ``group``. An HDF5 object copy into another file
        (a sweep file's cases) keeps the attachments' object references unchanged, so that
        they point nowhere in the new file: the copy is attached again. Every attachment
        stays inside one group, so nothing outside ``group`` refers to what is removed.

    Raises
    ------
    ValueError
        When an axis cannot be a dimension: its name is taken by a dataset that is not its
        scale, a dataset has another number of axes than its ``axes`` names, or two datasets
        of one group give an axis different lengths (a bug of the writer, never of input).
    """
    datasets: list[h5py.Dataset] = []

    def visit(_name: str, node: object) -> None:
        if not isinstance(node, h5py.Dataset):
            return
        if relink:
            for attr in _ATTACHMENT_ATTRS:
                if attr in node.attrs:
                    del node.attrs[attr]
        if "axes" in node.attrs and text(node.attrs["axes"]) != "scalar":
            datasets.append(node)

    group.visititems(visit)
    coordinates = set()
    for dataset in datasets:  # coordinate variables first: the others attach to them
        axes = _axes(dataset)
        if len(axes) == 1 and dataset.name.rsplit("/", 1)[-1] == axes[0]:
            if not h5py.h5ds.is_scale(dataset.id):
                dataset.make_scale(axes[0])
            coordinates.add(dataset.name)
    for dataset in datasets:
        if dataset.name in coordinates:
            continue
        for index, axis in enumerate(_axes(dataset)):
            dataset.dims[index].attach_scale(_scale(dataset, axis, dataset.shape[index]))


def _axes(dataset: h5py.Dataset) -> tuple[str, ...]:
    axes = tuple(text(dataset.attrs["axes"]).split(","))
    if len(axes) != dataset.ndim:
        raise ValueError(
            f"{dataset.name} has {dataset.ndim} axes but its axes attribute names {axes}"
        )
    return axes


def _scale(dataset: h5py.Dataset, axis: str, length: int) -> h5py.Dataset:
    """Return the scale of ``axis`` in ``dataset``'s group, made (with no data) if absent."""
    parent = dataset.parent
    if axis not in parent:
        scale = parent.create_dataset(axis, shape=(length,), dtype="f4")  # never written
        scale.make_scale(f"{NOT_A_VARIABLE}{length:10d}")
        scale.attrs["units"] = "1"  # every dataset of a results file has units
        scale.attrs["description"] = f"dimension scale of the axis {axis!r}; holds no data"
        return scale
    scale = parent[axis]
    if not isinstance(scale, h5py.Dataset) or not h5py.h5ds.is_scale(scale.id):
        raise ValueError(
            f"{parent.name}/{axis} is not a dimension scale, so {dataset.name} cannot name an "
            f"axis {axis!r}: rename one of them in results/layout.py"
        )
    if scale.shape != (length,):
        raise ValueError(
            f"{dataset.name} has {length} along axis {axis!r}, its dimension {scale.name} has "
            f"{scale.shape[0] if scale.shape else 0}"
        )
    return scale
