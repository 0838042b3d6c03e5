//! What the targets share: the budget, and reading bytes as one format's file.

/// Small enough that a decompression bomb is refused, not allocated.
pub const BUDGET: tankseg_formats::Budget = tankseg_formats::Budget {
    max_points: 1 << 20,
    max_segmented: 1 << 20,
    hint: "",
};

/// Reads `signature` then `data` as a file named `name`, through the format-detecting reader.
/// An error is fine, a panic or abort is a bug.
pub fn read_as(signature: &[u8], name: &str, data: &[u8]) {
    let mut bytes = signature.to_vec();
    bytes.extend_from_slice(data);
    let len = bytes.len() as u64;
    let source = std::io::Cursor::new(bytes);
    let _ = tankseg_formats::read(source, len, name, &BUDGET, &mut |_, _| {});
}
