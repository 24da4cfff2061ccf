//! LabVIEW .tdms binary reader.
