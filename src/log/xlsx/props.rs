//! An .xlsx workbook's document properties (`docProps/core.xml`: title, subject,
//! creator, keywords, description, ...), read from the zip container with the zip
//! crate, bounded: a core.xml over [`MAX_CORE_XML_BYTES`] is left unread (with a
//! warning), and its text is scanned once, start to end. They go into
//! `Log.properties` under their element names (`title`, `keywords`, ...), where
//! [`crate::log::synthetic`] looks for `SYNTHETIC`.

use std::collections::BTreeMap;
use std::io::{Read, Seek};

/// The largest docProps/core.xml read (a few hundred bytes in Excel's files).
pub const MAX_CORE_XML_BYTES: u64 = 64 * 1024;

/// The core properties of the workbook in `r`, by element name (namespace prefix
/// dropped), the text with XML entities decoded; empty when `r` is not a zip or
/// has no readable docProps/core.xml. The second value is a warning when the
/// member is too large to read.
pub fn core_properties<R: Read + Seek>(r: R) -> (BTreeMap<String, String>, Option<String>) {
    let Ok(mut zip) = zip::ZipArchive::new(r) else {
        return (BTreeMap::new(), None);
    };
    let Ok(member) = zip.by_name("docProps/core.xml") else {
        return (BTreeMap::new(), None);
    };
    let mut bytes = Vec::new();
    if member
        .take(MAX_CORE_XML_BYTES + 1)
        .read_to_end(&mut bytes)
        .is_err()
    {
        return (BTreeMap::new(), None);
    }
    if bytes.len() as u64 > MAX_CORE_XML_BYTES {
        let why = format!(
            "docProps/core.xml is larger than {MAX_CORE_XML_BYTES} bytes: the document properties are not read"
        );
        return (BTreeMap::new(), Some(why));
    }
    (parse(&String::from_utf8_lossy(&bytes)), None)
}

/// Every element that holds text only (`<dc:title>..</dc:title>`), by local name;
/// elements holding other elements (the root) are passed through, so their
/// children are read. One pass: each element's text is looked at up to the next `<`.
fn parse(xml: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut rest = xml;
    while let Some(open) = rest.find('<') {
        rest = &rest[open + 1..];
        let Some(close) = rest.find('>') else {
            break;
        };
        let tag = &rest[..close];
        rest = &rest[close + 1..];
        if tag.starts_with(['?', '!', '/']) || tag.ends_with('/') {
            continue;
        }
        let qname = tag.split_whitespace().next().unwrap_or_default();
        let text_end = rest.find('<').unwrap_or(rest.len());
        let after = &rest[text_end..];
        if after
            .strip_prefix("</")
            .and_then(|a| a.strip_prefix(qname))
            .is_some_and(|a| a.starts_with('>'))
        {
            let local = qname.rsplit(':').next().unwrap_or(qname);
            let text = unescape(rest[..text_end].trim());
            if !local.is_empty() && !text.is_empty() {
                out.insert(local.to_string(), text);
            }
            rest = &after[2 + qname.len() + 1..];
        }
    }
    out
}

/// XML character data with its entities decoded (the five named ones and numeric
/// references); an unknown entity stays as written.
fn unescape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(amp) = rest.find('&') {
        out.push_str(&rest[..amp]);
        rest = &rest[amp..];
        let Some(semi) = rest.find(';').filter(|&k| k <= 12) else {
            out.push('&');
            rest = &rest[1..];
            continue;
        };
        let name = &rest[1..semi];
        let decoded = match name {
            "amp" => Some('&'),
            "lt" => Some('<'),
            "gt" => Some('>'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            _ => name
                .strip_prefix("#x")
                .map(|h| u32::from_str_radix(h, 16))
                .or_else(|| name.strip_prefix('#').map(str::parse::<u32>))
                .and_then(|n| n.ok())
                .and_then(char::from_u32),
        };
        match decoded {
            Some(c) => {
                out.push(c);
                rest = &rest[semi + 1..];
            }
            None => {
                out.push('&');
                rest = &rest[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Cursor, Write};

    fn zip_of(members: &[(&str, &[u8])]) -> Vec<u8> {
        let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
        for (name, bytes) in members {
            w.start_file(*name, zip::write::SimpleFileOptions::default())
                .unwrap();
            w.write_all(bytes).unwrap();
        }
        w.finish().unwrap().into_inner()
    }

    #[test]
    fn the_properties_rust_xlsxwriter_writes_are_read_back_by_name() {
        // A workbook written with these properties: each comes back under its
        // element's local name, entities decoded (the title holds & and <).
        let props = rust_xlsxwriter::DocProperties::new()
            .set_title("Lift test 3 & 4 <site B>")
            .set_author("LabVIEW")
            .set_keywords("SYNTHETIC, test")
            .set_comment("a comment");
        let mut wb = rust_xlsxwriter::Workbook::new();
        wb.set_properties(&props);
        wb.add_worksheet().write_number(0, 0, 1.0).unwrap();
        let bytes = wb.save_to_buffer().unwrap();
        let (p, warning) = core_properties(Cursor::new(bytes));
        assert_eq!(warning, None);
        assert_eq!(p["title"], "Lift test 3 & 4 <site B>");
        assert_eq!(p["creator"], "LabVIEW");
        assert_eq!(p["keywords"], "SYNTHETIC, test");
        assert_eq!(p["description"], "a comment");
        // The root element (which holds the others) is not a property.
        assert!(!p.contains_key("coreProperties"), "{p:?}");
    }

    #[test]
    fn entities_nesting_and_bad_markup_parse_to_what_the_text_says() {
        let p = parse(
            "<?xml version=\"1.0\"?><r:root><a:x k=\"1\">&#83;&#x59;N &amp;c &bogus; &</a:x>\
             <y/><z></z><w>open",
        );
        assert_eq!(p.len(), 1, "{p:?}");
        assert_eq!(p["x"], "SYN &c &bogus; &");
        assert!(parse("").is_empty() && parse("<<<>>>").is_empty());
    }

    #[test]
    fn a_large_core_xml_is_not_read_and_says_so_other_zips_give_nothing() {
        let big = format!(
            "<cp:coreProperties><dc:title>SYNTHETIC</dc:title>{}</cp:coreProperties>",
            " ".repeat(MAX_CORE_XML_BYTES as usize)
        );
        let z = zip_of(&[("docProps/core.xml", big.as_bytes())]);
        let (p, warning) = core_properties(Cursor::new(z));
        assert!(p.is_empty());
        assert!(warning.unwrap().contains("larger than 65536 bytes"));
        let z = zip_of(&[("xl/workbook.xml", b"<workbook/>")]);
        assert_eq!(core_properties(Cursor::new(z)), (BTreeMap::new(), None));
        assert_eq!(
            core_properties(Cursor::new(b"not a zip".to_vec())),
            (BTreeMap::new(), None)
        );
    }
}
