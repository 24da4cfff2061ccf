//! Bounds on a spreadsheet's zip container (xlsx, xlsm, ods) before calamine opens
//! it: every member is inflated once into a counter (never into memory), so a zip
//! bomb is refused at [`MAX_ZIP_MEMBER_BYTES`] per member or
//! [`MAX_ZIP_TOTAL_BYTES`] in all, whatever sizes its headers declare; and no
//! shared string of an xlsx (`<si>` element of `xl/sharedStrings.xml`) may exceed
//! [`MAX_SHARED_STRING_BYTES`] (calamine holds them all in memory).

use std::io::{Read, Seek};

use anyhow::bail;

use crate::limits::{MAX_SHARED_STRING_BYTES, MAX_ZIP_MEMBER_BYTES, MAX_ZIP_TOTAL_BYTES};

/// Checks the zip in `r` (`source` names it); not a zip: Ok (the reader says why).
pub fn check<R: Read + Seek>(r: R, source: &str) -> anyhow::Result<()> {
    let Ok(mut zip) = zip::ZipArchive::new(r) else {
        return Ok(());
    };
    let mut total = 0u64;
    let mut buf = vec![0u8; 1 << 16];
    for i in 0..zip.len() {
        let Ok(mut member) = zip.by_index(i) else {
            continue;
        };
        let name = member.name().map(|n| n.to_string()).unwrap_or_default();
        if member.size() > MAX_ZIP_MEMBER_BYTES {
            bail!(
                "{source}: the zip member {name} declares {} bytes inflated, more than the limit of {MAX_ZIP_MEMBER_BYTES}",
                member.size()
            );
        }
        let shared = name.eq_ignore_ascii_case("xl/sharedStrings.xml");
        let n = match inflate(&mut member, shared, &mut buf) {
            Ok(n) => n,
            // A corrupt member: calamine reports it with its own words.
            Err(Inflate::Io) => continue,
            Err(Inflate::Member(n)) => bail!(
                "{source}: the zip member {name} inflates to more than {n} bytes, the limit is {MAX_ZIP_MEMBER_BYTES} (a zip bomb?)"
            ),
            Err(Inflate::SharedString(n)) => bail!(
                "{source}: a shared string of {name} is at least {n} bytes long, the limit is {MAX_SHARED_STRING_BYTES} (Excel holds at most 32767 characters in a cell)"
            ),
        };
        total += n;
        if total > MAX_ZIP_TOTAL_BYTES {
            bail!(
                "{source}: the zip members inflate to more than {total} bytes, the limit is {MAX_ZIP_TOTAL_BYTES} (a zip bomb?)"
            );
        }
    }
    Ok(())
}

enum Inflate {
    Io,
    Member(u64),
    SharedString(usize),
}

/// Inflates `r` into a counter; with `shared`, also measures the distance between
/// consecutive `<si` tags. A tag split across two reads is missed, which can only
/// overestimate a string by its neighbour (each at most 128 KiB in a valid file).
fn inflate(r: &mut impl Read, shared: bool, buf: &mut [u8]) -> Result<u64, Inflate> {
    let finder = memchr::memmem::Finder::new(b"<si");
    let mut total = 0u64;
    let mut since = 0usize;
    loop {
        let n = match r.read(buf) {
            Ok(0) => return Ok(total),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(_) => return Err(Inflate::Io),
        };
        total += n as u64;
        if total > MAX_ZIP_MEMBER_BYTES {
            return Err(Inflate::Member(total));
        }
        if shared {
            let mut last = 0;
            for pos in finder.find_iter(&buf[..n]) {
                since += pos - last;
                if since > MAX_SHARED_STRING_BYTES {
                    return Err(Inflate::SharedString(since));
                }
                since = 0;
                last = pos;
            }
            since += n - last;
            if since > MAX_SHARED_STRING_BYTES {
                return Err(Inflate::SharedString(since));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Cursor, Write};

    fn zip_of(members: &[(&str, &[u8])]) -> Vec<u8> {
        let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
        for (name, bytes) in members {
            let opts = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Deflated);
            w.start_file(*name, opts).unwrap();
            w.write_all(bytes).unwrap();
        }
        w.finish().unwrap().into_inner()
    }

    #[test]
    fn a_long_shared_string_is_refused_short_ones_pass() {
        let long = format!("<sst><si><t>{}</t></si></sst>", "a".repeat(2 << 20));
        let z = zip_of(&[("xl/sharedStrings.xml", long.as_bytes())]);
        let e = check(Cursor::new(z), "b.xlsx").unwrap_err().to_string();
        assert!(e.contains("a shared string of xl/sharedStrings.xml"), "{e}");
        let many = "<si><t>abc</t></si>".repeat(100_000);
        let z = zip_of(&[("xl/sharedStrings.xml", many.as_bytes())]);
        check(Cursor::new(z), "b.xlsx").unwrap();
        check(Cursor::new(b"not a zip".to_vec()), "b.xlsx").unwrap();
    }
}
