//! A stored (uncompressed) zip archive writer with CRC-32, enough for an `.fmu`: FMI asks for a
//! zip, not for compression, and every importer reads the stored method. Our own few dozen
//! lines instead of the `zip` crate (see the README's FMU section for the measured cost).

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as zip stores it.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut table = [0u32; 256];
    for (i, t) in table.iter_mut().enumerate() {
        let mut c = i as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
        *t = c;
    }
    let mut crc = !0u32;
    for &b in bytes {
        crc = table[((crc ^ b as u32) & 0xFF) as usize] ^ (crc >> 8);
    }
    !crc
}

/// The bytes of a zip archive holding `files` (path inside the archive, contents), stored,
/// in the given order. Paths use `/`; sizes must fit zip's 32 bits (an error otherwise).
pub fn archive(files: &[(String, Vec<u8>)]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    let small = |n: usize, what: &str| {
        u32::try_from(n)
            .map_err(|_| format!("{what} is over 4 GiB, more than a zip without zip64 holds"))
    };
    for (name, data) in files {
        let offset = small(out.len(), "the archive")?;
        let size = small(data.len(), name)?;
        let crc = crc32(data);
        let name_len = u16::try_from(name.len()).map_err(|_| format!("path too long: {name}"))?;
        // Local file header: version 2.0, no flags, stored, time 00:00 1 Jan 1980.
        let header = |sig: u32, central: bool| {
            let mut h = Vec::new();
            h.extend_from_slice(&sig.to_le_bytes());
            if central {
                h.extend_from_slice(&20u16.to_le_bytes()); // made by
            }
            h.extend_from_slice(&20u16.to_le_bytes()); // needed
            h.extend_from_slice(&0u16.to_le_bytes()); // flags
            h.extend_from_slice(&0u16.to_le_bytes()); // stored
            h.extend_from_slice(&0u16.to_le_bytes()); // time
            h.extend_from_slice(&0x21u16.to_le_bytes()); // date: 1980-01-01
            h.extend_from_slice(&crc.to_le_bytes());
            h.extend_from_slice(&size.to_le_bytes());
            h.extend_from_slice(&size.to_le_bytes());
            h.extend_from_slice(&name_len.to_le_bytes());
            h.extend_from_slice(&0u16.to_le_bytes()); // extra
            if central {
                h.extend_from_slice(&0u16.to_le_bytes()); // comment
                h.extend_from_slice(&0u16.to_le_bytes()); // disk
                h.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
                h.extend_from_slice(&0u32.to_le_bytes()); // external attributes
                h.extend_from_slice(&offset.to_le_bytes());
            }
            h.extend_from_slice(name.as_bytes());
            h
        };
        out.extend_from_slice(&header(0x0403_4b50, false));
        out.extend_from_slice(data);
        central.extend_from_slice(&header(0x0201_4b50, true));
    }
    let start = small(out.len(), "the archive")?;
    let n = u16::try_from(files.len()).map_err(|_| "more than 65535 files".to_string())?;
    let central_len = small(central.len(), "the directory")?;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&[0u8; 4]); // disk numbers
    out.extend_from_slice(&n.to_le_bytes());
    out.extend_from_slice(&n.to_le_bytes());
    out.extend_from_slice(&central_len.to_le_bytes());
    out.extend_from_slice(&start.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_of_the_check_string() {
        // The standard check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn archive_layout() {
        let z = archive(&[("a.txt".into(), b"hello".to_vec())]).unwrap();
        assert_eq!(&z[0..4], &[0x50, 0x4b, 0x03, 0x04]);
        // local header 30 + name 5 + data 5, central 46 + 5, end 22
        assert_eq!(z.len(), 30 + 5 + 5 + 46 + 5 + 22);
        assert_eq!(&z[z.len() - 22..z.len() - 18], &[0x50, 0x4b, 0x05, 0x06]);
    }
}
