"""The STAFF-SC quicklook subscriber's parts (docs/quicklook.md): time, quality bits, the
sensitivity curve, stream accounting, the rolling window and the PNG panels. The program is
services/quicklook/staff_quicklook.py."""
