//! Flash and static RAM of a firmware image, read from its ELF section headers (32-bit, little
//! endian): flash is every allocated section below RAM plus the initial values of `.data`;
//! static RAM is every allocated section at or above the RAM base (`.data`, `.bss`, `.uninit`).

use std::path::Path;

use super::error::HilError;

/// Start of the board's RAM (mps2-an386).
pub const RAM_BASE: u32 = 0x2000_0000;

/// Sizes of a firmware image [bytes].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ImageSize {
    /// Flash: code, read-only data, vector table and `.data`'s initial values.
    pub flash_bytes: u64,
    /// Static RAM: `.data`, `.bss` and any other allocated RAM section (not the stack).
    pub static_ram_bytes: u64,
}

const SHF_ALLOC: u32 = 0x2;
const SHT_NOBITS: u32 = 8;

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

/// The sizes of the ELF image `bytes`.
pub fn image_size(bytes: &[u8]) -> Result<ImageSize, String> {
    if bytes.get(..4) != Some(b"\x7fELF".as_slice()) {
        return Err("not an ELF file".into());
    }
    if bytes.get(4) != Some(&1) || bytes.get(5) != Some(&1) {
        return Err("not a 32-bit little-endian ELF".into());
    }
    let bad = || "section headers out of the file".to_string();
    let shoff = u32_at(bytes, 0x20).ok_or_else(bad)? as usize;
    let shentsize = usize::from(u16_at(bytes, 0x2E).ok_or_else(bad)?);
    let shnum = usize::from(u16_at(bytes, 0x30).ok_or_else(bad)?);
    if shentsize < 0x28 {
        return Err(format!("section header size {shentsize} < 40"));
    }
    let mut size = ImageSize::default();
    for i in 0..shnum {
        let h = shoff + i * shentsize;
        let kind = u32_at(bytes, h + 0x04).ok_or_else(bad)?;
        let flags = u32_at(bytes, h + 0x08).ok_or_else(bad)?;
        let addr = u32_at(bytes, h + 0x0C).ok_or_else(bad)?;
        let len = u64::from(u32_at(bytes, h + 0x14).ok_or_else(bad)?);
        if flags & SHF_ALLOC == 0 {
            continue;
        }
        if addr >= RAM_BASE {
            size.static_ram_bytes += len;
            if kind != SHT_NOBITS {
                // Initial values of RAM data live in flash.
                size.flash_bytes += len;
            }
        } else {
            size.flash_bytes += len;
        }
    }
    Ok(size)
}

/// The sizes of the firmware image at `path`.
pub fn image_size_of(path: &Path) -> Result<ImageSize, HilError> {
    let bytes = std::fs::read(path).map_err(|e| HilError::Elf {
        path: path.into(),
        problem: e.to_string(),
    })?;
    image_size(&bytes).map_err(|problem| HilError::Elf {
        path: path.into(),
        problem,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal ELF with the given sections (type, flags, addr, size).
    fn elf(sections: &[(u32, u32, u32, u32)]) -> Vec<u8> {
        let mut b = vec![0u8; 0x34];
        b[..6].copy_from_slice(b"\x7fELF\x01\x01");
        let shoff = b.len() as u32;
        b[0x20..0x24].copy_from_slice(&shoff.to_le_bytes());
        b[0x2E..0x30].copy_from_slice(&40u16.to_le_bytes());
        b[0x30..0x32].copy_from_slice(&(sections.len() as u16).to_le_bytes());
        for &(kind, flags, addr, size) in sections {
            let mut h = [0u8; 40];
            h[4..8].copy_from_slice(&kind.to_le_bytes());
            h[8..12].copy_from_slice(&flags.to_le_bytes());
            h[12..16].copy_from_slice(&addr.to_le_bytes());
            h[20..24].copy_from_slice(&size.to_le_bytes());
            b.extend_from_slice(&h);
        }
        b
    }

    #[test]
    fn flash_and_ram_are_summed_by_address_and_kind() {
        let image = elf(&[
            (1, SHF_ALLOC, 0x0, 0x400),                    // vector table
            (1, SHF_ALLOC | 0x4, 0x400, 30_000),           // text
            (1, 0, 0, 9_999),                              // debug info: not allocated
            (1, SHF_ALLOC, RAM_BASE, 64),                  // .data
            (SHT_NOBITS, SHF_ALLOC, RAM_BASE + 64, 1_000), // .bss
        ]);
        let s = image_size(&image).unwrap();
        assert_eq!(s.flash_bytes, 0x400 + 30_000 + 64);
        assert_eq!(s.static_ram_bytes, 64 + 1_000);
        assert!(image_size(b"\x7fELF\x02\x01").is_err());
        assert!(image_size(b"MZ").is_err());
        let mut cut = image.clone();
        cut.truncate(0x40);
        assert!(image_size(&cut).is_err());
    }
}
