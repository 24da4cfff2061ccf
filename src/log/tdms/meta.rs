//! TDMS metadata: the byte cursor, data types, property values, raw-data indexes
//! (plain and DAQmx) and the per-segment object list with its incremental rules.

use std::rc::Rc;

/// ToC flags of the lead-in (the ToC word itself is always little-endian).
pub const TOC_META_DATA: u32 = 1 << 1;
pub const TOC_NEW_OBJ_LIST: u32 = 1 << 2;
pub const TOC_RAW_DATA: u32 = 1 << 3;
pub const TOC_INTERLEAVED: u32 = 1 << 5;
pub const TOC_BIG_ENDIAN: u32 = 1 << 6;
// kTocDAQmxRawData (1 << 7) needs no test: DAQmx raw-data indexes give the layout.

pub const NO_RAW_DATA: u32 = 0xFFFF_FFFF;
pub const SAME_AS_PREVIOUS: u32 = 0;
pub const FORMAT_CHANGING_SCALER: u32 = 0x0000_1269;
pub const DIGITAL_LINE_SCALER: u32 = 0x0000_126A;
/// The digital line scaler's value in NI's format description (files use 0x126A).
pub const DIGITAL_LINE_SCALER_DOC: u32 = 0x0000_1369;

/// Reading past the end of a byte range: where, how much was needed, where it ends.
#[derive(Debug)]
pub struct Short {
    pub at: usize,
    pub need: usize,
    pub end: usize,
}

/// A bounds-checked reader over `buf[..end]` in one byte order.
pub struct Bytes<'a> {
    buf: &'a [u8],
    pub pos: usize,
    end: usize,
    pub be: bool,
}

impl<'a> Bytes<'a> {
    pub fn new(buf: &'a [u8], pos: usize, end: usize, be: bool) -> Self {
        Bytes {
            buf,
            pos,
            end: end.min(buf.len()),
            be,
        }
    }

    pub fn remaining(&self) -> usize {
        self.end.saturating_sub(self.pos)
    }

    pub fn take(&mut self, n: usize) -> Result<&'a [u8], Short> {
        if n > self.remaining() {
            return Err(Short {
                at: self.pos,
                need: n,
                end: self.end,
            });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], Short> {
        let s = self.take(N)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    pub fn u8(&mut self) -> Result<u8, Short> {
        Ok(self.array::<1>()?[0])
    }

    pub fn u32(&mut self) -> Result<u32, Short> {
        let a = self.array::<4>()?;
        Ok(if self.be {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        })
    }

    pub fn u64(&mut self) -> Result<u64, Short> {
        let a = self.array::<8>()?;
        Ok(if self.be {
            u64::from_be_bytes(a)
        } else {
            u64::from_le_bytes(a)
        })
    }

    /// A length-prefixed (u32) UTF-8 string; invalid UTF-8 is replaced, not refused.
    pub fn string(&mut self) -> Result<String, Short> {
        let n = self.u32()? as usize;
        let s = self.take(n)?;
        Ok(String::from_utf8_lossy(s).into_owned())
    }
}

/// TDMS data types (tdsDataType codes) that the reader knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    Void,
    I8,
    I16,
    I32,
    I64,
    U8,
    U16,
    U32,
    U64,
    F32,
    F64,
    Ext,
    Str,
    Bool,
    Time,
    CplxF32,
    CplxF64,
    DaqmxRaw,
}

impl Ty {
    pub fn from_code(code: u32) -> Option<Ty> {
        Some(match code {
            0 => Ty::Void,
            1 => Ty::I8,
            2 => Ty::I16,
            3 => Ty::I32,
            4 => Ty::I64,
            5 => Ty::U8,
            6 => Ty::U16,
            7 => Ty::U32,
            8 => Ty::U64,
            9 | 0x19 => Ty::F32,
            10 | 0x1A => Ty::F64,
            11 | 0x1B => Ty::Ext,
            0x20 => Ty::Str,
            0x21 => Ty::Bool,
            0x44 => Ty::Time,
            0x0008_000C => Ty::CplxF32,
            0x0010_000D => Ty::CplxF64,
            0xFFFF_FFFF => Ty::DaqmxRaw,
            _ => return None,
        })
    }

    /// The type codes of DAQmx scalers differ from the TDMS ones.
    pub fn from_daqmx_code(code: u32) -> Option<Ty> {
        Some(match code {
            0 => Ty::U8,
            1 => Ty::I8,
            2 => Ty::U16,
            3 => Ty::I16,
            4 => Ty::U32,
            5 => Ty::I32,
            6 => Ty::U64,
            7 => Ty::I64,
            8 => Ty::F32,
            9 => Ty::F64,
            0xFFFF_FFFF => Ty::Time,
            _ => return None,
        })
    }

    /// Bytes per value on disk (None: variable or unknown).
    pub fn size(self) -> Option<usize> {
        match self {
            Ty::I8 | Ty::U8 | Ty::Bool => Some(1),
            Ty::I16 | Ty::U16 => Some(2),
            Ty::I32 | Ty::U32 | Ty::F32 => Some(4),
            Ty::I64 | Ty::U64 | Ty::F64 | Ty::CplxF32 => Some(8),
            Ty::Time | Ty::CplxF64 => Some(16),
            Ty::Void | Ty::Ext | Ty::Str | Ty::DaqmxRaw => None,
        }
    }

    /// Types whose values become f64 samples.
    pub fn numeric(self) -> bool {
        !matches!(
            self,
            Ty::Void | Ty::Ext | Ty::Str | Ty::CplxF32 | Ty::CplxF64 | Ty::DaqmxRaw
        )
    }

    pub fn name(self) -> &'static str {
        match self {
            Ty::Void => "void",
            Ty::I8 => "i8",
            Ty::I16 => "i16",
            Ty::I32 => "i32",
            Ty::I64 => "i64",
            Ty::U8 => "u8",
            Ty::U16 => "u16",
            Ty::U32 => "u32",
            Ty::U64 => "u64",
            Ty::F32 => "f32",
            Ty::F64 => "f64",
            Ty::Ext => "extended float",
            Ty::Str => "string",
            Ty::Bool => "bool",
            Ty::Time => "timestamp",
            Ty::CplxF32 => "complex f32",
            Ty::CplxF64 => "complex f64",
            Ty::DaqmxRaw => "DAQmx raw data",
        }
    }
}

/// A property value as stored.
#[derive(Debug, Clone, PartialEq)]
pub enum Prop {
    Int(i64),
    UInt(u64),
    Float(f64),
    /// An f32 property, kept as f32 so that its text is the short form (0.1).
    Single(f32),
    Bool(bool),
    Text(String),
    /// Seconds since 1904-01-01 00:00 UTC and fractions of 2^-64 s.
    Time(i64, u64),
    Complex(f64, f64),
}

impl Prop {
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Prop::Int(v) => Some(*v as f64),
            Prop::UInt(v) => Some(*v as f64),
            Prop::Float(v) => Some(*v),
            Prop::Single(v) => Some(f64::from(*v)),
            Prop::Bool(b) => Some(f64::from(u8::from(*b))),
            Prop::Text(s) => s.trim().parse().ok(),
            Prop::Time(..) | Prop::Complex(..) => None,
        }
    }
}

/// Reads one property value of type `code`.
pub fn read_prop(b: &mut Bytes, code: u32) -> Result<Result<Prop, String>, Short> {
    let Some(ty) = Ty::from_code(code) else {
        return Ok(Err(format!(
            "unknown property data type 0x{code:08X}, expected a tdsDataType"
        )));
    };
    let be = b.be;
    macro_rules! num {
        ($t:ty, $n:expr) => {{
            let a: [u8; $n] = b.array::<$n>()?;
            if be {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            }
        }};
    }
    Ok(Ok(match ty {
        Ty::I8 => Prop::Int(i64::from(b.u8()? as i8)),
        Ty::I16 => Prop::Int(i64::from(num!(i16, 2))),
        Ty::I32 => Prop::Int(i64::from(num!(i32, 4))),
        Ty::I64 => Prop::Int(num!(i64, 8)),
        Ty::U8 => Prop::UInt(u64::from(b.u8()?)),
        Ty::U16 => Prop::UInt(u64::from(num!(u16, 2))),
        Ty::U32 => Prop::UInt(u64::from(num!(u32, 4))),
        Ty::U64 => Prop::UInt(num!(u64, 8)),
        Ty::F32 => Prop::Single(num!(f32, 4)),
        Ty::F64 => Prop::Float(num!(f64, 8)),
        Ty::Str => Prop::Text(b.string()?),
        Ty::Bool => Prop::Bool(b.u8()? != 0),
        Ty::Time => {
            let (secs, frac) = if be {
                let s = num!(i64, 8);
                (s, num!(u64, 8))
            } else {
                let f = num!(u64, 8);
                (num!(i64, 8), f)
            };
            Prop::Time(secs, frac)
        }
        Ty::CplxF32 => {
            let re = num!(f32, 4);
            Prop::Complex(f64::from(re), f64::from(num!(f32, 4)))
        }
        Ty::CplxF64 => {
            let re = num!(f64, 8);
            Prop::Complex(re, num!(f64, 8))
        }
        Ty::Void | Ty::Ext | Ty::DaqmxRaw => {
            return Ok(Err(format!(
                "property data type {} (0x{code:08X}) cannot be read",
                ty.name()
            )));
        }
    }))
}

/// One DAQmx scaler: where its values sit in a raw buffer's records.
#[derive(Debug, Clone, PartialEq)]
pub struct Scaler {
    pub ty: Ty,
    pub buffer: u32,
    pub byte_offset: u32,
    /// Digital line scalers: the bit within the byte.
    pub bit: Option<u8>,
    pub scale_id: u32,
}

/// A raw-data index: how an object's values are laid out in each chunk.
#[derive(Debug, Clone, PartialEq)]
pub enum Index {
    Plain {
        ty: Ty,
        n: u64,
        /// Bytes per chunk (n * size, or the stated total for strings).
        bytes: u64,
    },
    Daqmx {
        ty: Ty,
        n: u64,
        scalers: Vec<Scaler>,
        widths: Vec<u32>,
    },
}

impl Index {
    pub fn ty(&self) -> Ty {
        match self {
            Index::Plain { ty, .. } | Index::Daqmx { ty, .. } => *ty,
        }
    }

    pub fn n(&self) -> u64 {
        match self {
            Index::Plain { n, .. } | Index::Daqmx { n, .. } => *n,
        }
    }
}

/// Reads a raw-data index after its header word `header` (not 0 or 0xFFFFFFFF).
pub fn read_index(b: &mut Bytes, header: u32) -> Result<Result<Index, String>, Short> {
    let code = b.u32()?;
    let Some(ty) = Ty::from_code(code) else {
        return Ok(Err(format!(
            "unknown data type 0x{code:08X} in a raw data index, expected a tdsDataType"
        )));
    };
    let dimension = b.u32()?;
    if dimension != 1 {
        return Ok(Err(format!(
            "array dimension {dimension} in a raw data index, expected 1"
        )));
    }
    let n = b.u64()?;
    let digital = header == DIGITAL_LINE_SCALER || header == DIGITAL_LINE_SCALER_DOC;
    if header == FORMAT_CHANGING_SCALER || digital {
        let count = b.u32()? as usize;
        let per = if digital { 17 } else { 20 };
        if count.saturating_mul(per) > b.remaining() {
            return Err(Short {
                at: b.pos,
                need: count.saturating_mul(per),
                end: b.pos + b.remaining(),
            });
        }
        let mut scalers = Vec::with_capacity(count);
        for _ in 0..count {
            let code = b.u32()?;
            let buffer = b.u32()?;
            let offset = b.u32()?;
            let (byte_offset, bit) = if digital {
                let _bitmap = b.u8()?;
                (offset / 8, Some((offset % 8) as u8))
            } else {
                let _bitmap = b.u32()?;
                (offset, None)
            };
            let scale_id = b.u32()?;
            let Some(sty) = Ty::from_daqmx_code(code) else {
                return Ok(Err(format!(
                    "unknown DAQmx scaler data type {code}, expected 0 to 9"
                )));
            };
            scalers.push(Scaler {
                ty: sty,
                buffer,
                byte_offset,
                bit,
                scale_id,
            });
        }
        let count = b.u32()? as usize;
        if count.saturating_mul(4) > b.remaining() {
            return Err(Short {
                at: b.pos,
                need: count.saturating_mul(4),
                end: b.pos + b.remaining(),
            });
        }
        let mut widths = Vec::with_capacity(count);
        for _ in 0..count {
            widths.push(b.u32()?);
        }
        if ty != Ty::DaqmxRaw && scalers.len() != 1 {
            return Ok(Err(format!(
                "a {} DAQmx channel with {} scalers, expected 1",
                ty.name(),
                scalers.len()
            )));
        }
        return Ok(Ok(Index::Daqmx {
            ty,
            n,
            scalers,
            widths,
        }));
    }
    let bytes = match ty {
        Ty::Str => b.u64()?,
        _ => match ty.size() {
            Some(size) => match n.checked_mul(size as u64) {
                Some(bytes) => bytes,
                None => return Ok(Err(format!("{n} values of {} overflow", ty.name()))),
            },
            None => {
                return Ok(Err(format!(
                    "raw data of type {} (0x{code:08X}) cannot be read",
                    ty.name()
                )));
            }
        },
    };
    Ok(Ok(Index::Plain { ty, n, bytes }))
}

/// An object (root, group or channel) and what has been read for it so far.
#[derive(Debug, Default)]
pub struct Object {
    pub path: String,
    /// Properties in order of first appearance; later segments overwrite values.
    pub props: Vec<(String, Prop)>,
    /// The latest raw-data index (for index 0, "same as previous").
    pub last: Option<Rc<Index>>,
    /// The first data type seen for this object.
    pub ty: Option<Ty>,
    pub values: Vec<f64>,
    /// DAQmx raw-data channels: the values of each scaler, by scale id.
    pub scaled: Vec<(u32, Vec<f64>)>,
    /// Timestamp channels: the first timestamp (values are seconds since it).
    pub t0: Option<(i64, u64)>,
}

impl Object {
    pub fn set_prop(&mut self, name: String, value: Prop) {
        match self.props.iter_mut().find(|(n, _)| *n == name) {
            Some(p) => p.1 = value,
            None => self.props.push((name, value)),
        }
    }

    pub fn prop(&self, name: &str) -> Option<&Prop> {
        self.props.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }

    pub fn scaler_values(&mut self, scale_id: u32) -> &mut Vec<f64> {
        let i = match self.scaled.iter().position(|(id, _)| *id == scale_id) {
            Some(i) => i,
            None => {
                self.scaled.push((scale_id, Vec::new()));
                self.scaled.len() - 1
            }
        };
        &mut self.scaled[i].1
    }
}

/// An object of a segment's list.
#[derive(Debug, Clone)]
pub struct Entry {
    pub obj: usize,
    pub index: Option<Rc<Index>>,
    pub has_data: bool,
}
