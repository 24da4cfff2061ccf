//! LabVIEW .lvm text reader.
