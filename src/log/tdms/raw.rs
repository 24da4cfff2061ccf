//! TDMS raw data: decoding values from a segment's bytes into the objects' f64
//! vectors, for contiguous, interleaved and DAQmx layouts, with several chunks per
//! segment and a shorter last chunk. Every read is bounds-checked against the slice.

use super::meta::{Entry, Index, Object, Scaler, Ty};

/// 2^-64: one unit of a TDMS timestamp's fraction, in seconds.
const FRACTION: f64 = 1.0 / 18_446_744_073_709_551_616.0;

/// How one segment's raw data is laid out.
pub struct Layout {
    pub be: bool,
    pub interleaved: bool,
    /// The lead-in gave no size (all ones) or the file ends early.
    pub incomplete: bool,
}

/// Appends `count` values of `ty` found at `data[first + k * stride]` to `out`
/// (fewer if the slice ends first). Timestamps become seconds since `t0`, which
/// is set from the first timestamp seen.
pub fn decode(
    ty: Ty,
    be: bool,
    data: &[u8],
    first: usize,
    count: usize,
    stride: usize,
    out: &mut Vec<f64>,
    t0: &mut Option<(i64, u64)>,
) {
    let Some(size) = ty.size() else { return };
    if stride < size || first > data.len() || data.len() - first < size {
        return;
    }
    let fit = (data.len() - first - size) / stride + 1;
    let count = count.min(fit);
    out.reserve(count);
    let src = &data[first..];
    macro_rules! each {
        ($n:literal, $t:ty) => {{
            for c in src.chunks(stride).take(count) {
                let mut a = [0u8; $n];
                a.copy_from_slice(&c[..$n]);
                let v = if be {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                };
                out.push(v as f64);
            }
        }};
    }
    match ty {
        Ty::I8 => each!(1, i8),
        Ty::U8 => each!(1, u8),
        Ty::I16 => each!(2, i16),
        Ty::U16 => each!(2, u16),
        Ty::I32 => each!(4, i32),
        Ty::U32 => each!(4, u32),
        Ty::I64 => each!(8, i64),
        Ty::U64 => each!(8, u64),
        Ty::F32 => each!(4, f32),
        Ty::F64 => each!(8, f64),
        Ty::Bool => {
            for c in src.chunks(stride).take(count) {
                out.push(if c[0] != 0 { 1.0 } else { 0.0 });
            }
        }
        Ty::Time => {
            for c in src.chunks(stride).take(count) {
                let mut a = [0u8; 8];
                let mut z = [0u8; 8];
                a.copy_from_slice(&c[..8]);
                z.copy_from_slice(&c[8..16]);
                let (secs, frac) = if be {
                    (i64::from_be_bytes(a), u64::from_be_bytes(z))
                } else {
                    (i64::from_le_bytes(z), u64::from_le_bytes(a))
                };
                let (s0, f0) = *t0.get_or_insert((secs, frac));
                let ds = (i128::from(secs) - i128::from(s0)) as f64;
                let df = (frac as f64 - f0 as f64) * FRACTION;
                out.push(ds + df);
            }
        }
        Ty::Void | Ty::Ext | Ty::Str | Ty::CplxF32 | Ty::CplxF64 | Ty::DaqmxRaw => {}
    }
}

/// Reads one segment's raw data `data` for the objects of `entries` that have data.
/// Returns an error text for layouts that cannot be read; `warn` gets what could
/// be read past.
pub fn read_segment(
    objects: &mut [Object],
    entries: &[Entry],
    data: &[u8],
    layout: &Layout,
    warn: &mut dyn FnMut(String),
) -> Result<(), String> {
    let items: Vec<(usize, &Index)> = entries
        .iter()
        .filter(|e| e.has_data)
        .filter_map(|e| e.index.as_deref().map(|i| (e.obj, i)))
        .collect();
    if items.is_empty() {
        if !data.is_empty() {
            warn(format!(
                "{} bytes of raw data but no object announces data; skipped",
                data.len()
            ));
        }
        return Ok(());
    }
    let daqmx = items
        .iter()
        .filter(|(_, i)| matches!(i, Index::Daqmx { .. }))
        .count();
    if daqmx > 0 && daqmx < items.len() {
        return Err("the segment mixes DAQmx and plain raw data, expected one kind".into());
    }
    let job = Job {
        items: &items,
        data,
        layout,
    };
    if daqmx > 0 {
        job.daqmx(objects, warn)
    } else if layout.interleaved {
        job.interleaved(objects, warn)
    } else {
        job.contiguous(objects, warn)
    }
}

/// One segment's raw data to read: the objects with data and their indexes, the
/// bytes, their layout.
#[derive(Clone, Copy)]
struct Job<'a> {
    items: &'a [(usize, &'a Index)],
    data: &'a [u8],
    layout: &'a Layout,
}

fn plain(index: &Index) -> (Ty, u64, u64) {
    match index {
        Index::Plain { ty, n, bytes } => (*ty, *n, *bytes),
        Index::Daqmx { ty, n, .. } => (*ty, *n, 0),
    }
}

fn to_usize(v: u64, what: &str) -> Result<usize, String> {
    usize::try_from(v).map_err(|_| format!("{what} {v} does not fit in memory"))
}

impl Job<'_> {
    fn contiguous(
        &self,
        objects: &mut [Object],
        warn: &mut dyn FnMut(String),
    ) -> Result<(), String> {
        let mut chunk: u64 = 0;
        for (_, i) in self.items {
            chunk = chunk
                .checked_add(plain(i).2)
                .ok_or("the chunk size overflows")?;
        }
        if chunk == 0 {
            if !self.data.is_empty() {
                warn(format!(
                    "{} bytes of raw data but the objects announce 0 values; skipped",
                    self.data.len()
                ));
            }
            return Ok(());
        }
        let len = self.data.len() as u64;
        let chunks = len / chunk;
        let rem = len % chunk;
        let mut pos = 0usize;
        for _ in 0..chunks {
            for &(obj, index) in self.items {
                let (ty, n, bytes) = plain(index);
                let bytes = to_usize(bytes, "a chunk of")?;
                let o = &mut objects[obj];
                if ty.numeric() {
                    let size = ty.size().unwrap_or(1);
                    decode(
                        ty,
                        self.layout.be,
                        &self.data[pos..pos + bytes],
                        0,
                        to_usize(n, "a value count of")?,
                        size,
                        &mut o.values,
                        &mut o.t0,
                    );
                }
                pos += bytes;
            }
        }
        if rem > 0 {
            warn(format!(
                "the raw data ({len} bytes) is not a whole number of chunks ({chunk} bytes); the last, partial chunk was read"
            ));
            if self.items.iter().any(|(_, i)| i.ty() == Ty::Str) {
                return Ok(());
            }
            // Values per object in the partial chunk (as npTDMS computes them).
            let mut counts = Vec::with_capacity(self.items.len());
            if !self.layout.incomplete {
                for (_, i) in self.items {
                    let n = u128::from(i.n());
                    counts.push((n * u128::from(rem) / u128::from(chunk)) as u64);
                }
            } else {
                let mut left = rem;
                for (_, i) in self.items {
                    let (_, n, bytes) = plain(i);
                    let size = i.ty().size().unwrap_or(1) as u64;
                    if left > bytes {
                        counts.push(n);
                        left -= bytes;
                    } else {
                        counts.push(left / size);
                        left = 0;
                    }
                }
            }
            for (&(obj, index), count) in self.items.iter().zip(counts) {
                let ty = index.ty();
                let size = ty.size().unwrap_or(1);
                let count = to_usize(count, "a value count of")?;
                let bytes = count.saturating_mul(size).min(self.data.len() - pos);
                let o = &mut objects[obj];
                if ty.numeric() {
                    decode(
                        ty,
                        self.layout.be,
                        &self.data[pos..pos + bytes],
                        0,
                        count,
                        size,
                        &mut o.values,
                        &mut o.t0,
                    );
                }
                pos += bytes;
            }
        }
        Ok(())
    }

    fn interleaved(
        &self,
        objects: &mut [Object],
        warn: &mut dyn FnMut(String),
    ) -> Result<(), String> {
        if self.items.iter().any(|(_, i)| i.ty().size().is_none()) {
            if self.items.len() == 1 {
                // A single string channel flagged interleaved is stored contiguously.
                return self.contiguous(objects, warn);
            }
            return Err("interleaved data with a string or unsized channel cannot be read".into());
        }
        let n = self.items[0].1.n();
        if self.items.iter().any(|(_, i)| i.n() != n) {
            return Err(
                "interleaved channels with different value counts, expected one count".into(),
            );
        }
        let stride: usize = self
            .items
            .iter()
            .map(|(_, i)| i.ty().size().unwrap_or(0))
            .sum();
        if stride == 0 || n == 0 {
            return Ok(());
        }
        let rows = self.data.len() / stride;
        let per_chunk = (n as u128) * (stride as u128);
        if !(self.data.len() as u128).is_multiple_of(per_chunk) {
            warn(format!(
                "the interleaved raw data ({} bytes) is not a whole number of chunks ({per_chunk} bytes); read {rows} rows",
                self.data.len()
            ));
        }
        let mut offset = 0;
        for &(obj, index) in self.items {
            let ty = index.ty();
            let o = &mut objects[obj];
            decode(
                ty,
                self.layout.be,
                self.data,
                offset,
                rows,
                stride,
                &mut o.values,
                &mut o.t0,
            );
            offset += ty.size().unwrap_or(0);
        }
        Ok(())
    }

    /// DAQmx raw data: per chunk, one raw buffer after another; buffer `b` holds
    /// `n_b` records of `width_b` bytes, each scaler reading its bytes at its offset.
    fn daqmx(&self, objects: &mut [Object], warn: &mut dyn FnMut(String)) -> Result<(), String> {
        let dims = daqmx_buffers(self.items)?;
        let mut chunk: u64 = 0;
        for &(n, w) in &dims {
            chunk = n
                .checked_mul(w)
                .and_then(|b| chunk.checked_add(b))
                .ok_or("the DAQmx chunk size overflows")?;
        }
        if chunk == 0 {
            return Ok(());
        }
        let len = self.data.len() as u64;
        let chunks = len / chunk;
        let rem = len % chunk;
        // Scalers may share record bytes (8 digital lines per byte), but many more
        // values than bits of data means a corrupt index, not a file to expand.
        let per_chunk: u128 = self
            .items
            .iter()
            .filter_map(|(_, i)| match i {
                Index::Daqmx { scalers, .. } => Some(scalers),
                Index::Plain { .. } => None,
            })
            .flatten()
            .map(|s| u128::from(dims[s.buffer as usize].0))
            .sum();
        if per_chunk * (u128::from(chunks) + 1) > 8 * u128::from(len) + 1024 {
            return Err(format!(
                "the DAQmx scalers would make {per_chunk} values per {chunk}-byte chunk, more than the data's bits; expected at most one value per bit"
            ));
        }
        let mut pos = 0usize;
        let mut read_chunk = |dims: &[(u64, u64)], pos: &mut usize| -> Result<(), String> {
            for (b, &(n, w)) in dims.iter().enumerate() {
                let bytes = to_usize(n * w, "a DAQmx buffer of")?;
                let buf = &self.data[*pos..*pos + bytes];
                for &(obj, index) in self.items {
                    let Index::Daqmx { ty, scalers, .. } = index else {
                        continue;
                    };
                    for s in scalers.iter().filter(|s| s.buffer as usize == b) {
                        let o = &mut objects[obj];
                        push_scaler(o, *ty, s, self.layout.be, buf, n as usize, w as usize);
                    }
                }
                *pos += bytes;
            }
            Ok(())
        };
        for _ in 0..chunks {
            read_chunk(&dims, &mut pos)?;
        }
        if rem > 0 {
            warn(format!(
                "the DAQmx raw data ({len} bytes) is not a whole number of chunks ({chunk} bytes); the last, partial chunk was read"
            ));
            let mut left = rem;
            let partial: Vec<(u64, u64)> = dims
                .iter()
                .map(|&(n, w)| {
                    let total = n * w;
                    if left > total {
                        left -= total;
                        (n, w)
                    } else {
                        let k = left.checked_div(w).unwrap_or(0);
                        left = 0;
                        (k, w)
                    }
                })
                .collect();
            read_chunk(&partial, &mut pos)?;
        }
        Ok(())
    }
}

/// The raw buffers of a DAQmx segment: (records per chunk, record width in bytes)
/// each, the widths the same for every channel and every scaler inside its record.
fn daqmx_buffers(items: &[(usize, &Index)]) -> Result<Vec<(u64, u64)>, String> {
    let mut widths: Option<&[u32]> = None;
    let mut dims: Vec<(u64, u64)> = Vec::new();
    for (_, index) in items {
        let Index::Daqmx {
            n,
            scalers,
            widths: w,
            ..
        } = index
        else {
            continue;
        };
        match widths {
            None => {
                widths = Some(w);
                dims = w.iter().map(|&w| (0, u64::from(w))).collect();
            }
            Some(first) if first != w.as_slice() => {
                return Err(format!(
                    "DAQmx raw data widths {w:?} differ from the segment's {first:?}, expected the same for every channel"
                ));
            }
            Some(_) => {}
        }
        for s in scalers {
            let b = s.buffer as usize;
            let Some(d) = dims.get_mut(b) else {
                return Err(format!(
                    "a DAQmx scaler reads raw buffer {b}, but there are {} buffers",
                    w.len()
                ));
            };
            let size = s.ty.size().unwrap_or(0) as u64;
            if u64::from(s.byte_offset) + size > d.1 {
                return Err(format!(
                    "a DAQmx scaler reads {size} bytes at byte {} of a {}-byte record",
                    s.byte_offset, d.1
                ));
            }
            d.0 = d.0.max(*n);
        }
    }
    Ok(dims)
}

fn push_scaler(o: &mut Object, ty: Ty, s: &Scaler, be: bool, buf: &[u8], n: usize, w: usize) {
    let first = s.byte_offset as usize;
    if ty == Ty::DaqmxRaw {
        let mut t0 = o.t0;
        let out = o.scaler_values(s.scale_id);
        decode(s.ty, be, buf, first, n, w, out, &mut t0);
        o.t0 = t0;
    } else {
        let start = o.values.len();
        decode(s.ty, be, buf, first, n, w, &mut o.values, &mut o.t0);
        if let Some(bit) = s.bit {
            for v in &mut o.values[start..] {
                *v = ((*v as u64 >> bit) & 1) as f64;
            }
        }
    }
}
