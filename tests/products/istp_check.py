"""ISTP/IACG attribute check of a product file, written from the ISTP guidelines (CDAWeb's "ISTP
Metadata Guidelines": global and variable attributes), for netCDF-4 (read with netCDF4) and CDF
(read with services/products/staff_cdf.py) alike.

Checked: the mandatory global attributes; for every variable VAR_TYPE (data, support_data or
metadata), CATDESC and FIELDNAM; for data variables DEPEND_0, DISPLAY_TYPE, FILLVAL, FORMAT, UNITS,
VALIDMIN, VALIDMAX and a label (LABLAXIS, or LABL_PTR_1 for a vector); for time-varying support
data DEPEND_0, FILLVAL, UNITS; DEPEND_0 names a time variable (TT2000: CDF_TIME_TT2000, or int64 in
ns in netCDF) with the same number of records; LABL_PTR_n names a metadata variable with one label
per element of dimension n; DEPEND_1 names an existing variable of the right length.
"""

MANDATORY_GLOBAL = ["Project", "Source_name", "Discipline", "Data_type", "Descriptor", "Data_version",
                    "Logical_file_id", "PI_name", "PI_affiliation", "TEXT", "Instrument_type", "Mission_group",
                    "Logical_source", "Logical_source_description"]
DATA_ATTRS = ["CATDESC", "DEPEND_0", "DISPLAY_TYPE", "FIELDNAM", "FILLVAL", "FORMAT", "UNITS", "VALIDMIN",
              "VALIDMAX", "VAR_TYPE"]


class Var:
    """A variable as the checker sees it: attributes, records (None: not record-varying), shape
    of one record, whether it is a TT2000 time."""

    def __init__(self, attrs, records, record_shape, is_tt2000):
        self.attrs, self.records, self.record_shape, self.is_tt2000 = attrs, records, record_shape, is_tt2000


def from_netcdf(path):
    import netCDF4
    ds = netCDF4.Dataset(path)
    out = {}
    for name, v in ds.variables.items():
        attrs = {k: v.getncattr(k) for k in v.ncattrs()}
        unlimited = v.dimensions and ds.dimensions[v.dimensions[0]].isunlimited()
        records = v.shape[0] if unlimited else None
        shape = tuple(v.shape[1:] if unlimited else v.shape)
        is_tt = str(v.dtype) == "int64" and attrs.get("units") == "ns" and attrs.get("TIME_BASE") == "J2000"
        out[name] = Var(attrs, records, shape, is_tt)
    globals_ = {k: ds.getncattr(k) for k in ds.ncattrs()}
    ds.close()
    return globals_, out


def from_cdf(path):
    import staff_cdf
    cdf = staff_cdf.read(path)
    out = {}
    for name, v in cdf.variables.items():
        records = v.values.shape[0] if v.record_varying else None
        shape = tuple(v.values.shape[1:] if v.record_varying else v.values.shape)
        if v.data_type == 51:  # a CDF_CHAR's string length is not a dimension
            shape = tuple(shape)
        out[name] = Var(v.attrs, records, shape, v.data_type == staff_cdf.TT2000)
    return cdf.attrs, out


def check(globals_, variables):
    """A list of problems (empty: the file passes)."""
    problems = []
    for g in MANDATORY_GLOBAL:
        if g not in globals_ or str(globals_[g]).strip() == "":
            problems.append(f"global attribute {g} missing")
    for name, v in variables.items():
        vt = v.attrs.get("VAR_TYPE")
        if vt not in ("data", "support_data", "metadata"):
            problems.append(f"{name}: VAR_TYPE {vt!r} is not data, support_data or metadata")
        for a in ("CATDESC", "FIELDNAM"):
            if a not in v.attrs:
                problems.append(f"{name}: {a} missing")
        if vt == "data":
            for a in DATA_ATTRS:
                if a not in v.attrs:
                    problems.append(f"{name}: {a} missing (data variable)")
            if v.record_shape and "LABL_PTR_1" not in v.attrs and "DEPEND_1" not in v.attrs:
                problems.append(f"{name}: an array without LABL_PTR_1 or DEPEND_1")
            if not v.record_shape and "LABLAXIS" not in v.attrs:
                problems.append(f"{name}: a scalar without LABLAXIS")
        if vt == "support_data" and v.records is not None and not v.is_tt2000:
            for a in ("DEPEND_0", "FILLVAL", "UNITS"):
                if a not in v.attrs:
                    problems.append(f"{name}: {a} missing (time-varying support data)")
        if v.records is not None and not v.is_tt2000:
            dep = v.attrs.get("DEPEND_0")
            t = variables.get(dep) if dep else None
            if dep and t is None:
                problems.append(f"{name}: DEPEND_0 {dep} does not exist")
            elif t is not None:
                if not t.is_tt2000:
                    problems.append(f"{name}: DEPEND_0 {dep} is not a TT2000 time variable")
                if t.records != v.records:
                    problems.append(f"{name}: {v.records} records but DEPEND_0 {dep} has {t.records}")
        for i in (1, 2, 3):
            ptr = v.attrs.get(f"LABL_PTR_{i}")
            if ptr is None:
                continue
            lab = variables.get(ptr)
            if lab is None:
                problems.append(f"{name}: LABL_PTR_{i} {ptr} does not exist")
            elif lab.attrs.get("VAR_TYPE") != "metadata":
                problems.append(f"{name}: LABL_PTR_{i} {ptr} is not metadata")
            elif len(v.record_shape) < i or lab.record_shape[0] != v.record_shape[i - 1]:
                problems.append(f"{name}: LABL_PTR_{i} {ptr} has {lab.record_shape} labels for {v.record_shape}")
        dep1 = v.attrs.get("DEPEND_1")
        if dep1 is not None:
            d = variables.get(dep1)
            if d is None:
                problems.append(f"{name}: DEPEND_1 {dep1} does not exist")
            elif not v.record_shape or d.record_shape[-1:] != v.record_shape[:1]:
                problems.append(f"{name}: DEPEND_1 {dep1} of shape {d.record_shape} for {v.record_shape}")
    return problems
