//! Binary numbers as point-cloud files store them: PLY's property types and PCD's TYPE and SIZE
//! pairs name the same few integers and floats.

/// Decodes one value at the start of a slice (see [`Scalar::decoder`]).
pub(crate) type Decoder = fn(&[u8]) -> f64;

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    pub fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    pub fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The value at the start of `b` (which holds at least [`Scalar::size`] bytes).
    pub fn decode(self, b: &[u8], big_endian: bool) -> f64 {
        self.decoder(big_endian)(b)
    }

    /// The function that decodes this type in this byte order: chosen once per file, so that a
    /// reader's per-record loop makes no decision per value.
    pub fn decoder(self, big_endian: bool) -> Decoder {
        macro_rules! num {
            ($t:ty, $n:expr) => {{
                fn le(b: &[u8]) -> f64 {
                    let a: [u8; $n] = b[..$n].try_into().expect("the caller sized the record");
                    <$t>::from_le_bytes(a) as f64
                }
                fn be(b: &[u8]) -> f64 {
                    let a: [u8; $n] = b[..$n].try_into().expect("the caller sized the record");
                    <$t>::from_be_bytes(a) as f64
                }
                if big_endian {
                    be
                } else {
                    le
                }
            }};
        }
        match self {
            Scalar::I8 => |b| b[0] as i8 as f64,
            Scalar::U8 => |b| b[0] as f64,
            Scalar::I16 => num!(i16, 2),
            Scalar::U16 => num!(u16, 2),
            Scalar::I32 => num!(i32, 4),
            Scalar::U32 => num!(u32, 4),
            Scalar::I64 => num!(i64, 8),
            Scalar::U64 => num!(u64, 8),
            Scalar::F32 => num!(f32, 4),
            Scalar::F64 => num!(f64, 8),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_byte_orders() {
        assert_eq!(Scalar::I16.decode(&(-2i16).to_le_bytes(), false), -2.0);
        assert_eq!(Scalar::I16.decode(&(-2i16).to_be_bytes(), true), -2.0);
        assert_eq!(Scalar::F64.decode(&1.5f64.to_be_bytes(), true), 1.5);
        assert_eq!(Scalar::U64.decode(&7u64.to_le_bytes(), false), 7.0);
        assert_eq!(Scalar::I8.decode(&[0xff], false), -1.0);
    }
}
