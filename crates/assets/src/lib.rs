#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

/// The DejaVu Sans TrueType font (version 2.37, Bitstream Vera licence: `fonts/LICENSE-DejaVu.txt`).
pub static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// The licence text of [`DEJAVU_SANS`].
pub static DEJAVU_LICENSE: &str = include_str!("../fonts/LICENSE-DejaVu.txt");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn font_is_a_truetype_file() {
        // sfnt version 0x00010000 (TrueType outlines); the table directory follows.
        assert_eq!(&DEJAVU_SANS[..4], &[0, 1, 0, 0]);
        let tables = u16::from_be_bytes([DEJAVU_SANS[4], DEJAVU_SANS[5]]) as usize;
        let tags: Vec<&[u8]> = (0..tables).map(|i| &DEJAVU_SANS[12 + 16 * i..16 + 16 * i]).collect();
        for needed in [&b"glyf"[..], b"cmap", b"head", b"hmtx", b"name"] {
            assert!(tags.contains(&needed), "table {:?} missing", std::str::from_utf8(needed));
        }
        assert_eq!(DEJAVU_SANS.len(), 759_720);
    }

    #[test]
    fn licence_is_bitstream_vera() {
        assert!(DEJAVU_LICENSE.contains("License: bitstream-vera"));
        assert!(DEJAVU_LICENSE.contains("Copyright (c) 2003 by Bitstream, Inc."));
    }
}
