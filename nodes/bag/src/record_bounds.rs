//! Length fields inside an MCAP record body checked against the body before mcap
//! parses it: mcap (through binrw) reserves whatever length a string, byte array or
//! map claims before reading it, so one damaged length in a 78-byte file asked for a
//! 2.4 GB allocation (found by the `mcap` fuzz target). Layouts per the MCAP spec.

/// Opcodes of the MCAP spec's records.
mod op {
    pub const HEADER: u8 = 0x01;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const ATTACHMENT: u8 = 0x09;
    pub const ATTACHMENT_INDEX: u8 = 0x0A;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
}

/// A walk over a body's fields.
struct Fields<'a> {
    body: &'a [u8],
    pos: usize,
}

impl Fields<'_> {
    fn left(&self) -> usize {
        self.body.len().saturating_sub(self.pos)
    }

    /// Fixed-size fields, bytes.
    fn skip(&mut self, n: usize, what: &str) -> Result<(), String> {
        if n > self.left() {
            return Err(format!("{what} needs {n} bytes, {} left", self.left()));
        }
        self.pos += n;
        Ok(())
    }

    /// A length prefix of `width` bytes, then that many bytes.
    fn prefixed(&mut self, width: usize, what: &str) -> Result<&[u8], String> {
        let start = self.pos;
        self.skip(width, what)?;
        let mut le = [0u8; 8];
        le[..width].copy_from_slice(&self.body[start..start + width]);
        let len = u64::from_le_bytes(le);
        if len > self.left() as u64 {
            return Err(format!(
                "{what} claims {len} bytes, {} left in the record",
                self.left()
            ));
        }
        let data = &self.body[self.pos..self.pos + len as usize];
        self.pos += len as usize;
        Ok(data)
    }

    fn string(&mut self, what: &str) -> Result<(), String> {
        self.prefixed(4, what).map(|_| ())
    }

    /// A map of strings to strings: its byte length, then each entry's strings.
    fn string_map(&mut self, what: &str) -> Result<(), String> {
        let mut entries = Fields {
            body: self.prefixed(4, what)?,
            pos: 0,
        };
        while entries.left() > 0 {
            entries.string(&format!("{what} key"))?;
            entries.string(&format!("{what} value"))?;
        }
        Ok(())
    }
}

/// Record `op` parsed from `body` by mcap once its lengths are known to fit.
pub fn parse(op: u8, body: &[u8]) -> Result<mcap::records::Record<'_>, String> {
    check(op, body)?;
    mcap::read::parse_record(op, body).map_err(|e| e.to_string())
}

/// Whether every length inside record `op`'s `body` fits in it; the reason if not.
fn check(op: u8, body: &[u8]) -> Result<(), String> {
    let mut f = Fields { body, pos: 0 };
    match op {
        op::HEADER => {
            f.string("profile")?;
            f.string("library")
        }
        op::SCHEMA => {
            f.skip(2, "schema id")?;
            f.string("schema name")?;
            f.string("schema encoding")?;
            f.prefixed(4, "schema data").map(|_| ())
        }
        op::CHANNEL => {
            f.skip(4, "channel and schema ids")?;
            f.string("topic")?;
            f.string("message encoding")?;
            f.string_map("channel metadata")
        }
        op::CHUNK => {
            f.skip(28, "chunk times, size and CRC")?;
            f.string("chunk compression")?;
            f.prefixed(8, "chunk records").map(|_| ())
        }
        op::MESSAGE_INDEX => {
            f.skip(2, "channel id")?;
            f.prefixed(4, "message index entries").map(|_| ())
        }
        op::CHUNK_INDEX => {
            f.skip(32, "chunk times and position")?;
            f.prefixed(4, "message index offsets")?;
            f.skip(8, "message index length")?;
            f.string("chunk compression")
        }
        op::ATTACHMENT => {
            f.skip(16, "attachment times")?;
            f.string("attachment name")?;
            f.string("media type")?;
            f.prefixed(8, "attachment data").map(|_| ())
        }
        op::ATTACHMENT_INDEX => {
            f.skip(40, "attachment position, times and size")?;
            f.string("attachment name")?;
            f.string("media type")
        }
        op::STATISTICS => {
            f.skip(46, "statistics counts and times")?;
            f.prefixed(4, "channel message counts").map(|_| ())
        }
        op::METADATA => {
            f.string("metadata name")?;
            f.string_map("metadata")
        }
        op::METADATA_INDEX => {
            f.skip(16, "metadata position")?;
            f.string("metadata name")
        }
        // Fixed-size records, messages (their data is the rest) and unknown opcodes.
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(s: &str) -> Vec<u8> {
        [&(s.len() as u32).to_le_bytes()[..], s.as_bytes()].concat()
    }

    #[test]
    fn lengths_that_fit_pass_and_one_that_does_not_is_named() {
        let header = [string("ros2"), string("auv_bag")].concat();
        assert_eq!(check(op::HEADER, &header), Ok(()));
        let mut bad = header.clone();
        bad[0..4].copy_from_slice(&0x9300_0000u32.to_le_bytes());
        let e = check(op::HEADER, &bad).unwrap_err();
        assert!(e.contains("profile claims 2466250752 bytes"), "{e}");

        let metadata = [string("k"), string("v")].concat();
        let channel = [
            &[1, 0, 1, 0][..],
            &string("/t"),
            &string("cdr"),
            &(metadata.len() as u32).to_le_bytes(),
            &metadata,
        ]
        .concat();
        assert_eq!(check(op::CHANNEL, &channel), Ok(()));
        // A key inside the map that claims more than the map holds.
        let mut bad = channel.clone();
        let key = channel.len() - metadata.len();
        bad[key..key + 4].copy_from_slice(&40u32.to_le_bytes());
        let e = check(op::CHANNEL, &bad).unwrap_err();
        assert!(e.contains("channel metadata key claims 40 bytes"), "{e}");
        assert!(check(op::SCHEMA, &[1]).unwrap_err().contains("schema id"));
    }
}
