//! PNG encoding of the figures' RGB8 rasters.
//!
//! A figure is mostly flat background with axes, grid lines and a few curves.
//! Each row is stored with the PNG "Up" filter (the difference to the row above:
//! zero wherever a column does not change, which is almost everywhere) and
//! deflated by zlib at level 3. Measured on the 41 PNGs of the demo report
//! (flate2's zlib-rs backend): 6.4 MB in 0.79 s, against 7.6 MB in 2.3 s for the
//! png crate's default (Sub filter, level 6) and 19.2 MB in 0.38 s for its fast
//! mode; the encoding had been about 40 % of a campaign report's CPU.
//! The png crate offers no level between those, hence the few lines of
//! container (signature, IHDR, one IDAT, IEND; PNG spec section 5) written here.
//! Same pixels, same bytes: nothing here depends on time or on the machine.

use std::io::Write;

use anyhow::{Context, ensure};

/// The zlib level: 3 keeps most of level 6's ratio on figures at a third of its time.
const LEVEL: u32 = 3;

/// Encodes an RGB8 buffer of `size` (width, height in pixels) as PNG bytes.
pub fn encode_png(rgb: &[u8], size: (u32, u32)) -> anyhow::Result<Vec<u8>> {
    let (w, h) = size;
    let stride = w as usize * 3;
    ensure!(
        w > 0 && h > 0 && rgb.len() == stride * h as usize,
        "cannot encode the PNG: {} bytes for {w} x {h} RGB pixels (expected {})",
        rgb.len(),
        stride * h as usize
    );
    // Filtered scanlines: a filter-type byte (2 = Up) then the row minus the one above.
    let mut filtered = Vec::with_capacity(rgb.len() + h as usize);
    let mut above: &[u8] = &[];
    for row in rgb.chunks_exact(stride) {
        filtered.push(2);
        if above.is_empty() {
            filtered.extend_from_slice(row);
        } else {
            filtered.extend(row.iter().zip(above).map(|(x, b)| x.wrapping_sub(*b)));
        }
        above = row;
    }
    let mut z = flate2::write::ZlibEncoder::new(
        Vec::with_capacity(rgb.len() / 8),
        flate2::Compression::new(LEVEL),
    );
    z.write_all(&filtered).context("cannot encode the PNG")?;
    let idat = z.finish().context("cannot encode the PNG")?;

    let mut ihdr = Vec::with_capacity(13);
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    // bit depth 8, colour type 2 (RGB), deflate, adaptive filtering, no interlace
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);

    let mut out = Vec::with_capacity(idat.len() + 64);
    out.extend_from_slice(b"\x89PNG\r\n\x1a\n");
    chunk(&mut out, b"IHDR", &ihdr)?;
    chunk(&mut out, b"IDAT", &idat)?;
    chunk(&mut out, b"IEND", &[])?;
    Ok(out)
}

/// Appends one chunk: length, type, data, CRC-32 of type and data.
fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) -> anyhow::Result<()> {
    let len = u32::try_from(data.len())
        .ok()
        .filter(|&n| n < 1 << 31)
        .context("cannot encode the PNG: a chunk over 2 GiB")?;
    out.extend_from_slice(&len.to_be_bytes());
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let mut crc = crc32fast::Hasher::new();
    crc.update(kind);
    crc.update(data);
    out.extend_from_slice(&crc.finalize().to_be_bytes());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(bytes: &[u8]) -> (png::OutputInfo, Vec<u8>) {
        let mut r = png::Decoder::new(bytes).read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size()];
        let info = r.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (info, buf)
    }

    /// Round trip through an independent decoder (the png crate checks every CRC
    /// and the zlib Adler-32): the same size, colour type and every pixel back.
    #[test]
    fn round_trips_through_the_png_decoder() {
        let (w, h) = (37u32, 23u32);
        let rgb: Vec<u8> = (0..w * h * 3)
            .map(|i| ((i * 7919) % 251) as u8 ^ ((i / 111) as u8))
            .collect();
        let bytes = encode_png(&rgb, (w, h)).unwrap();
        let (info, back) = decode(&bytes);
        assert_eq!((info.width, info.height), (w, h));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        assert_eq!(back, rgb);
    }

    /// A flat white 400 x 300 figure is 360 000 bytes of pixels; with Up filtering
    /// every row after the first is zeros, so it packs to well under 1 % of that.
    #[test]
    fn a_flat_figure_packs_small_and_deterministically() {
        let rgb = vec![255u8; 400 * 300 * 3];
        let a = encode_png(&rgb, (400, 300)).unwrap();
        assert!(a.len() < 3_600, "{} bytes", a.len());
        assert_eq!(a, encode_png(&rgb, (400, 300)).unwrap());
        assert_eq!(decode(&a).1, rgb);
    }

    #[test]
    fn refuses_a_buffer_of_the_wrong_size() {
        let e = encode_png(&[0; 10], (2, 2)).unwrap_err().to_string();
        assert!(
            e.contains("10 bytes for 2 x 2 RGB pixels (expected 12)"),
            "{e}"
        );
    }
}
