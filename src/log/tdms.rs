//! LabVIEW .tdms binary reader (TDMS 1.0/2.0, versions 4712 and 4713).
//!
//! A TDMS file is a run of segments, each a 28-byte lead-in (`TDSm`, the ToC flags,
//! the version, the next-segment and raw-data offsets), optional metadata (objects
//! `/`, `/'group'`, `/'group'/'channel'` with raw-data indexes and properties) and
//! optional raw data in one or more chunks. What the reader handles:
//! - ToC flags kTocMetaData, kTocRawData, kTocNewObjList, kTocInterleavedData,
//!   kTocBigEndian (metadata and data big-endian; the ToC word stays little-endian),
//!   kTocDAQmxRawData.
//! - Incremental metadata: without kTocNewObjList the previous segment's object list
//!   carries over and objects are updated or appended; raw-data index 0 reuses the
//!   object's previous index, 0xFFFFFFFF means no data in this segment; a segment
//!   without kTocMetaData reuses the previous list as it is.
//! - Types i8..u64, f32, f64 (also with unit), bool, timestamps; strings and complex
//!   numbers are read past and kept out of the numeric channels (with a warning).
//! - DAQmx raw data (format-changing scaler 0x1269, digital-line scaler 0x126A),
//!   scaled by the `NI_Scale[n]_*` Linear/Polynomial properties of the channel, its
//!   group or the file (as npTDMS does); plain channels with such properties are
//!   scaled too unless `NI_Scaling_Status` is `scaled`.
//! - A last segment whose next-segment offset is all ones (or runs past the end of
//!   the file) is read to the end of the file, with a warning.
//!
//! Output: one [`Channel`](crate::log::Channel) per channel object, in order of first appearance, with
//! `group` = the group name and `name` = the channel name (either may hold `/`);
//! `unit_string` -> unit (as written, no conversion); `wf_increment` and
//! `wf_start_offset` (s) -> `XAxis::Uniform`; the first `wf_start_time` -> the log's
//! start time (ISO 8601, UTC); timestamp channels hold seconds since their first
//! value (ISO text in the property `t0`). Properties become text; the file's own
//! properties go to `Log.properties` by name, a group's as `[group] name`.

mod channels;
mod meta;
mod raw;
mod scale;

#[cfg(test)]
use scale::iso_time;

use super::Log;
use meta::{
    Bytes, Entry, NO_RAW_DATA, Object, SAME_AS_PREVIOUS, Short, TOC_BIG_ENDIAN, TOC_INTERLEAVED,
    TOC_META_DATA, TOC_NEW_OBJ_LIST, TOC_RAW_DATA,
};
use std::collections::{BTreeSet, HashMap};
use std::rc::Rc;

/// A reason a .tdms file cannot be read; messages name the file, the segment and
/// the byte offset.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TdmsError {
    #[error("{file}: not a TDMS file: expected the tag \"TDSm\" at byte 0, found {found}")]
    NotTdms { file: String, found: String },
    #[error("{file}: segment {segment} (lead-in at byte {start}), byte {offset}: {what}")]
    Segment {
        file: String,
        segment: usize,
        start: u64,
        offset: u64,
        what: String,
    },
}

const LEAD_IN: usize = 28;

/// Reads a whole .tdms file held in `bytes`; `source` names it in messages.
pub fn read_tdms(bytes: &[u8], source: &str) -> Result<Log, TdmsError> {
    if bytes.len() < 4 || &bytes[..4] != b"TDSm" {
        return Err(TdmsError::NotTdms {
            file: source.to_string(),
            found: describe_tag(&bytes[..bytes.len().min(4)]),
        });
    }
    let mut r = Reader {
        file: source,
        objects: Vec::new(),
        by_path: HashMap::new(),
        warnings: Vec::new(),
        warned: BTreeSet::new(),
    };
    r.read_segments(bytes)?;
    Ok(r.into_log())
}

fn describe_tag(tag: &[u8]) -> String {
    if tag.is_empty() {
        "an empty file".to_string()
    } else if tag.iter().all(|b| b.is_ascii_graphic() || *b == b' ') {
        format!("\"{}\"", String::from_utf8_lossy(tag))
    } else {
        let hex: Vec<String> = tag.iter().map(|b| format!("{b:02X}")).collect();
        format!("the bytes {}", hex.join(" "))
    }
}

struct Reader<'a> {
    file: &'a str,
    objects: Vec<Object>,
    by_path: HashMap<String, usize>,
    warnings: Vec<String>,
    /// Kinds of warning already given (each kind once, with its first place).
    warned: BTreeSet<String>,
}

/// A segment's lead-in, decoded: its ToC flags, byte order, and where its
/// metadata, raw data and end lie (byte offsets in the file).
struct Segment {
    toc: u32,
    be: bool,
    meta_start: usize,
    data_start: usize,
    end: usize,
    /// The segment runs to the end of the file (no size, or truncated).
    incomplete: bool,
}

/// Where an error happened, for messages.
struct At<'a> {
    file: &'a str,
    segment: usize,
    start: usize,
}

impl At<'_> {
    fn err(&self, offset: usize, what: impl Into<String>) -> TdmsError {
        TdmsError::Segment {
            file: self.file.to_string(),
            segment: self.segment,
            start: self.start as u64,
            offset: offset as u64,
            what: what.into(),
        }
    }

    fn short(&self, s: Short, part: &str) -> TdmsError {
        self.err(
            s.at,
            format!(
                "the {part} ends at byte {}, expected {} more bytes",
                s.end, s.need
            ),
        )
    }
}

impl<'a> Reader<'a> {
    fn warn(&mut self, kind: &str, text: String) {
        if self.warned.insert(kind.to_string()) {
            self.warnings.push(text);
        }
    }

    fn object(&mut self, path: String) -> usize {
        if let Some(&i) = self.by_path.get(&path) {
            return i;
        }
        let i = self.objects.len();
        self.by_path.insert(path.clone(), i);
        self.objects.push(Object {
            path,
            ..Object::default()
        });
        i
    }

    fn read_segments(&mut self, bytes: &[u8]) -> Result<(), TdmsError> {
        let mut pos = 0usize;
        let mut segment = 0usize;
        let mut previous: Option<Vec<Entry>> = None;
        let mut version_warned = false;
        while pos < bytes.len() {
            let at = At {
                file: self.file,
                segment,
                start: pos,
            };
            let Some(seg) = self.lead_in(bytes, &at, &mut version_warned)? else {
                break;
            };
            let entries = self.segment_entries(bytes, &seg, previous.as_ref(), &at)?;
            if seg.toc & TOC_RAW_DATA != 0 && seg.data_start < seg.end {
                self.segment_data(bytes, &seg, &entries, &at)?;
            }
            previous = Some(entries);
            segment += 1;
            if seg.incomplete {
                break;
            }
            pos = seg.end;
        }
        Ok(())
    }

    /// Decodes the lead-in at `at.start`; `None` when the file ends inside it (the
    /// bytes left are ignored, with a warning).
    fn lead_in(
        &mut self,
        bytes: &[u8],
        at: &At,
        version_warned: &mut bool,
    ) -> Result<Option<Segment>, TdmsError> {
        let (len, pos, segment) = (bytes.len(), at.start, at.segment);
        if len - pos < LEAD_IN {
            self.warn(
                "trailing",
                format!(
                    "segment {segment}: the file ends {} bytes into a lead-in; those bytes were ignored",
                    len - pos
                ),
            );
            return Ok(None);
        }
        if &bytes[pos..pos + 4] != b"TDSm" {
            return Err(at.err(
                pos,
                format!(
                    "expected the segment tag \"TDSm\", found {}",
                    describe_tag(&bytes[pos..pos + 4])
                ),
            ));
        }
        let mut toc_bytes = [0u8; 4];
        toc_bytes.copy_from_slice(&bytes[pos + 4..pos + 8]);
        let toc = u32::from_le_bytes(toc_bytes);
        let be = toc & TOC_BIG_ENDIAN != 0;
        let mut lead = Bytes::new(bytes, pos + 8, pos + LEAD_IN, be);
        let version = lead.u32().map_err(|s| at.short(s, "lead-in"))?;
        let next = lead.u64().map_err(|s| at.short(s, "lead-in"))?;
        let raw_offset = lead.u64().map_err(|s| at.short(s, "lead-in"))?;
        if version != 4712 && version != 4713 && !*version_warned {
            *version_warned = true;
            self.warnings.push(format!(
                "segment {segment}: version {version}, expected 4712 or 4713; read as TDMS 2.0"
            ));
        }
        let meta_start = pos + LEAD_IN;
        let (mut end, incomplete) = match (meta_start as u64).checked_add(next) {
            _ if next == u64::MAX => (len, true),
            Some(e) if e <= len as u64 => (e as usize, false),
            _ => (len, true),
        };
        if incomplete {
            self.warn(
                "incomplete",
                if next == u64::MAX {
                    format!(
                        "segment {segment} (byte {pos}) has no size (the writer stopped); read to the end of the file"
                    )
                } else {
                    format!(
                        "segment {segment} (byte {pos}) says it is {next} bytes long but the file ends first (truncated?); read to the end of the file"
                    )
                },
            );
        }
        let data_start = match (meta_start as u64).checked_add(raw_offset) {
            Some(d) if d <= end as u64 => d as usize,
            _ if incomplete => {
                // Truncated inside the metadata: read what is there, no data.
                end = len;
                len
            }
            _ => {
                return Err(at.err(
                    pos + 20,
                    format!(
                        "raw data offset {raw_offset} lies beyond the segment's end (next segment offset {next})"
                    ),
                ));
            }
        };
        Ok(Some(Segment {
            toc,
            be,
            meta_start,
            data_start,
            end,
            incomplete,
        }))
    }

    /// The segment's object list: its metadata read over `previous` (unless it
    /// starts a new list), or `previous` as it is when it has no metadata.
    fn segment_entries(
        &mut self,
        bytes: &[u8],
        seg: &Segment,
        previous: Option<&Vec<Entry>>,
        at: &At,
    ) -> Result<Vec<Entry>, TdmsError> {
        if seg.toc & TOC_META_DATA != 0 {
            let new_list = seg.toc & TOC_NEW_OBJ_LIST != 0;
            let base = if new_list { None } else { previous };
            let mut b = Bytes::new(bytes, seg.meta_start, seg.data_start, seg.be);
            return self.read_metadata(&mut b, base, at);
        }
        match previous {
            Some(p) => Ok(p.clone()),
            None if seg.toc & TOC_RAW_DATA != 0 && seg.data_start < seg.end => Err(at.err(
                at.start + 4,
                "raw data without metadata in the first segment, expected kTocMetaData",
            )),
            None => Ok(Vec::new()),
        }
    }

    /// Reads the segment's raw data into the objects of `entries`.
    fn segment_data(
        &mut self,
        bytes: &[u8],
        seg: &Segment,
        entries: &[Entry],
        at: &At,
    ) -> Result<(), TdmsError> {
        let layout = raw::Layout {
            be: seg.be,
            interleaved: seg.toc & TOC_INTERLEAVED != 0,
            incomplete: seg.incomplete,
        };
        // kTocDAQmxRawData needs no test: the DAQmx indexes give the layout.
        let mut notes: Vec<String> = Vec::new();
        raw::read_segment(
            &mut self.objects,
            entries,
            &bytes[seg.data_start..seg.end],
            &layout,
            &mut |w| notes.push(w),
        )
        .map_err(|what| at.err(seg.data_start, what))?;
        for n in notes {
            let kind = n.split(' ').skip(2).take(6).collect::<Vec<_>>().join(" ");
            self.warn(
                &kind,
                format!("segment {} (byte {}): {n}", at.segment, seg.data_start),
            );
        }
        Ok(())
    }

    /// Reads a segment's metadata into its object list (`base`: the previous list
    /// when the segment does not start a new one).
    fn read_metadata(
        &mut self,
        b: &mut Bytes,
        base: Option<&Vec<Entry>>,
        at: &At,
    ) -> Result<Vec<Entry>, TdmsError> {
        let mut list: Vec<Entry> = base.cloned().unwrap_or_default();
        let mut in_list: HashMap<usize, usize> =
            list.iter().enumerate().map(|(i, e)| (e.obj, i)).collect();
        let count_at = b.pos;
        let count = b.u32().map_err(|s| at.short(s, "metadata"))? as usize;
        // Each object takes at least 12 bytes (path length, index word, property count).
        if count.saturating_mul(12) > b.remaining() {
            return Err(at.err(
                count_at,
                format!(
                    "{count} objects announced but the metadata holds only {} bytes",
                    b.remaining()
                ),
            ));
        }
        for _ in 0..count {
            let path = b.string().map_err(|s| at.short(s, "metadata"))?;
            let obj = self.object(path);
            let previous_index = in_list
                .get(&obj)
                .and_then(|&i| list[i].index.clone())
                .or_else(|| self.objects[obj].last.clone());
            let entry = self.read_entry(b, obj, previous_index, at)?;
            match in_list.get(&obj) {
                Some(&i) => list[i] = entry,
                None => {
                    in_list.insert(obj, list.len());
                    list.push(entry);
                }
            }
            self.read_properties(b, obj, at)?;
        }
        Ok(list)
    }

    /// Reads object `obj`'s raw-data index word (and index) in a segment's
    /// metadata; `previous_index` is the one it had before (for 0 and "none").
    fn read_entry(
        &mut self,
        b: &mut Bytes,
        obj: usize,
        previous_index: Option<Rc<meta::Index>>,
        at: &At,
    ) -> Result<Entry, TdmsError> {
        let header_at = b.pos;
        let header = b.u32().map_err(|s| at.short(s, "metadata"))?;
        match header {
            NO_RAW_DATA => {
                return Ok(Entry {
                    obj,
                    index: previous_index,
                    has_data: false,
                });
            }
            SAME_AS_PREVIOUS => {
                return match previous_index {
                    Some(index) => Ok(Entry {
                        obj,
                        index: Some(index),
                        has_data: true,
                    }),
                    None => Err(at.err(
                        header_at,
                        format!(
                            "object {} says its raw data index is the same as before (0), but it has none before",
                            show(&self.objects[obj].path)
                        ),
                    )),
                };
            }
            _ => {}
        }
        let index = meta::read_index(b, header)
            .map_err(|s| at.short(s, "metadata"))?
            .map_err(|what| {
                at.err(
                    header_at,
                    format!("object {}: {what}", show(&self.objects[obj].path)),
                )
            })?;
        let o = &mut self.objects[obj];
        let ty = index.ty();
        match o.ty {
            None => o.ty = Some(ty),
            Some(t) if t != ty => {
                return Err(at.err(
                    header_at,
                    format!(
                        "object {}: data type changes from {} to {}, expected one type per channel",
                        show(&o.path),
                        t.name(),
                        ty.name()
                    ),
                ));
            }
            Some(_) => {}
        }
        let index = Rc::new(index);
        o.last = Some(index.clone());
        Ok(Entry {
            obj,
            index: Some(index),
            has_data: true,
        })
    }

    /// Reads object `obj`'s properties in a segment's metadata (count, then name,
    /// type code and value each).
    fn read_properties(&mut self, b: &mut Bytes, obj: usize, at: &At) -> Result<(), TdmsError> {
        let n_at = b.pos;
        let n = b.u32().map_err(|s| at.short(s, "metadata"))? as usize;
        if n.saturating_mul(8) > b.remaining() {
            return Err(at.err(
                n_at,
                format!(
                    "{n} properties announced but the metadata holds only {} bytes",
                    b.remaining()
                ),
            ));
        }
        for _ in 0..n {
            let name = b.string().map_err(|s| at.short(s, "metadata"))?;
            let code_at = b.pos;
            let code = b.u32().map_err(|s| at.short(s, "metadata"))?;
            let value = meta::read_prop(b, code)
                .map_err(|s| at.short(s, "metadata"))?
                .map_err(|what| {
                    at.err(
                        code_at,
                        format!(
                            "property \"{}\" of {}: {what}",
                            show(&name),
                            show(&self.objects[obj].path)
                        ),
                    )
                })?;
            self.objects[obj].set_prop(name, value);
        }
        Ok(())
    }
}

/// A name from the file for a message: control characters escaped, at most 60
/// characters.
fn show(s: &str) -> String {
    super::excerpt(s, 60)
}

/// `/'a'/'b'` -> ["a", "b"] (`''` inside quotes is one `'`); `/` -> [].
fn split_path(path: &str) -> Option<Vec<String>> {
    if path == "/" {
        return Some(Vec::new());
    }
    let mut parts = Vec::new();
    let mut chars = path.chars().peekable();
    while let Some(c) = chars.next() {
        if c != '/' || chars.next() != Some('\'') {
            return None;
        }
        let mut part = String::new();
        loop {
            match chars.next()? {
                '\'' if chars.peek() == Some(&'\'') => {
                    chars.next();
                    part.push('\'');
                }
                '\'' => break,
                ch => part.push(ch),
            }
        }
        parts.push(part);
    }
    Some(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_split_with_quotes_and_slashes() {
        assert_eq!(split_path("/"), Some(vec![]));
        assert_eq!(
            split_path("/'Mod2/ai0'/'it''s'").unwrap(),
            vec!["Mod2/ai0".to_string(), "it's".to_string()]
        );
        assert_eq!(split_path("/'open"), None);
    }

    #[test]
    fn iso_time_from_1904_epoch() {
        // 1970-01-01T00:00:00Z is 2082844800 s after the LabVIEW epoch (66 years,
        // 17 of them leap: (66 * 365 + 17) * 86400).
        assert_eq!(iso_time(2_082_844_800, 0), "1970-01-01T00:00:00Z");
        assert_eq!(iso_time(0, 1 << 63), "1904-01-01T00:00:00.5Z");
        // 2000-01-01 is 30 * 365 + 7 leap days = 10957 days after 1970-01-01;
        // + 31 (January) + 29 (leap February) = 11017 days is 2000-03-01, and the
        // day before is the leap day.
        assert_eq!(
            iso_time(2_082_844_800 + 11_017 * 86_400 + 3661, 0),
            "2000-03-01T01:01:01Z"
        );
        assert_eq!(
            iso_time(2_082_844_800 + 11_016 * 86_400, 0),
            "2000-02-29T00:00:00Z"
        );
    }
}
