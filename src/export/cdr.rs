//! CDR, the wire encoding of ROS 2 messages (the `cdr` message encoding of
//! an MCAP recording): little-endian, after the 4-byte encapsulation
//! header `00 01 00 00`; every primitive aligned to its own size (at most
//! 8) counted from the end of that header; a string is its `u32` length
//! with the NUL, its bytes and the NUL; a sequence its `u32` count and its
//! elements; a nested message its fields in order, with no padding of its
//! own.

/// One message being written.
#[derive(Debug, Clone)]
pub struct Cdr {
    buf: Vec<u8>,
}

/// Little-endian plain CDR (`CDR_LE`), options zero.
const ENCAPSULATION: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

impl Default for Cdr {
    fn default() -> Cdr {
        Cdr {
            buf: ENCAPSULATION.to_vec(),
        }
    }
}

impl Cdr {
    /// Pads to a multiple of `n` bytes past the encapsulation header.
    fn align(&mut self, n: usize) {
        while !(self.buf.len() - ENCAPSULATION.len()).is_multiple_of(n) {
            self.buf.push(0);
        }
    }

    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn f32(&mut self, v: f32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A sequence's (or string's) length.
    fn count(&mut self, n: usize) {
        self.u32(u32::try_from(n).expect("an export's sequences fit in u32"));
    }

    pub fn string(&mut self, s: &str) {
        self.count(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// `string[]`.
    pub fn strings(&mut self, items: &[&str]) {
        self.count(items.len());
        for s in items {
            self.string(s);
        }
    }

    /// `float64[]`.
    pub fn f64s(&mut self, items: &[f64]) {
        self.count(items.len());
        for &v in items {
            self.f64(v);
        }
    }

    /// The count of a sequence of nested messages, written next by the
    /// caller.
    pub fn sequence(&mut self, n: usize) {
        self.count(n);
    }

    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }
}

#[cfg(test)]
mod tests {
    use super::Cdr;

    fn bytes(write: impl FnOnce(&mut Cdr)) -> Vec<u8> {
        let mut c = Cdr::default();
        write(&mut c);
        c.into_bytes()
    }

    #[test]
    fn a_string_is_its_length_with_the_nul_then_the_bytes() {
        // std_msgs/msg/String {data: "hi"}
        assert_eq!(
            bytes(|c| c.string("hi")),
            [0, 1, 0, 0, 3, 0, 0, 0, b'h', b'i', 0]
        );
        assert_eq!(bytes(|c| c.string("")), [0, 1, 0, 0, 1, 0, 0, 0, 0]);
    }

    #[test]
    fn a_float64_is_aligned_to_8_past_the_header() {
        // std_msgs/msg/Float64 {data: 1.5}: no padding right after the header.
        assert_eq!(
            bytes(|c| c.f64(1.5)),
            [0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0xf8, 0x3f]
        );
        // std_msgs/msg/Header {stamp: {sec: 1, nanosec: 2}, frame_id: "a"}
        // then a float64: 14 bytes of header fields, 2 of padding.
        let got = bytes(|c| {
            c.i32(1);
            c.u32(2);
            c.string("a");
            c.f64(-2.0);
        });
        let want = [
            0, 1, 0, 0, // encapsulation
            1, 0, 0, 0, // sec
            2, 0, 0, 0, // nanosec
            2, 0, 0, 0, b'a', 0, // frame_id
            0, 0, // padding to 16
            0, 0, 0, 0, 0, 0, 0, 0xc0, // -2.0
        ];
        assert_eq!(got, want);
    }

    #[test]
    fn sequences_carry_their_count_and_align_each_element() {
        let got = bytes(|c| {
            c.strings(&["ab", "c"]);
            c.f64s(&[1.0]);
            c.f64s(&[]);
            c.f32(0.5);
        });
        let want = [
            0, 1, 0, 0, // encapsulation
            2, 0, 0, 0, // two strings
            3, 0, 0, 0, b'a', b'b', 0, // "ab"
            0, // padding to 12
            2, 0, 0, 0, b'c', 0, // "c"
            0, 0, // padding to 20
            1, 0, 0, 0, // one float64, already aligned at 24
            0, 0, 0, 0, 0, 0, 0xf0, 0x3f, // 1.0
            0, 0, 0, 0, // no float64
            0, 0, 0, 0x3f, // 0.5f32
        ];
        assert_eq!(got, want);
    }
}
