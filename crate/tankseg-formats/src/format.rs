//! The formats read and written: their registry ([`FORMATS`]) and detection from the content.

use crate::{ptx, xyz, FormatError};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Ply,
    /// LAS or LAZ (the `las` crate reads both).
    Las,
    E57,
    Pcd,
    Ptx,
    Xyz,
}

/// What tankseg knows of a format besides its reader and writer (PDAL's reader info is the
/// model): each fact is stated here once and every message and list is made from it.
pub struct FormatInfo {
    pub format: Format,
    /// What messages call it.
    pub name: &'static str,
    /// The file extensions it is read and written under.
    pub extensions: &'static [&'static str],
    /// Extensions it is only read under.
    pub also_reads: &'static [&'static str],
    /// How a file of it is told from its content.
    pub signature: Signature,
}

/// How a format is told from a file's first bytes, in [`FORMATS`]' order.
#[derive(Clone, Copy, Debug)]
pub enum Signature {
    /// The file starts with these bytes.
    Magic(&'static str),
    /// Its first non-empty line starts with one of these words.
    FirstLine(&'static [&'static str]),
    /// Its first lines are a PTX scan's header ([`ptx::looks_like_ptx`]).
    PtxHeader,
    /// Its first lines are rows of numbers ([`xyz::looks_like_xyz`]).
    Rows,
}

impl Signature {
    fn matches(self, head: &[u8]) -> bool {
        match self {
            Signature::Magic(m) => head.starts_with(m.as_bytes()),
            Signature::FirstLine(words) => {
                let text = String::from_utf8_lossy(head);
                let first = text.lines().map(str::trim).find(|l| !l.is_empty());
                first.is_some_and(|l| words.iter().any(|w| l.starts_with(w)))
            }
            Signature::PtxHeader => ptx::looks_like_ptx(head),
            Signature::Rows => xyz::looks_like_xyz(head),
        }
    }
}

impl FormatInfo {
    /// What a file of it is, for the message when a file named like one is not.
    pub fn expected(&self) -> String {
        match self.signature {
            Signature::Magic(m) => format!("{} (no '{m}' signature)", self.name),
            Signature::FirstLine(words) => {
                let words: Vec<String> = words.iter().map(|w| format!("'{w}'")).collect();
                format!("{} (no {} header)", self.name, words.join(" or "))
            }
            Signature::PtxHeader => format!("{} (no scan header: columns, rows, pose)", self.name),
            Signature::Rows => "a text file of coordinates (no line of numbers)".into(),
        }
    }
}

/// Every format tankseg reads, in the order lists name them.
pub const FORMATS: [FormatInfo; 6] = [
    FormatInfo {
        format: Format::Ply,
        name: "PLY",
        extensions: &["ply"],
        also_reads: &[],
        signature: Signature::Magic("ply"),
    },
    FormatInfo {
        format: Format::Las,
        name: "LAS/LAZ",
        extensions: &["las", "laz"],
        also_reads: &[],
        signature: Signature::Magic("LASF"),
    },
    FormatInfo {
        format: Format::E57,
        name: "E57",
        extensions: &["e57"],
        also_reads: &[],
        signature: Signature::Magic("ASTM-E57"),
    },
    FormatInfo {
        format: Format::Pcd,
        name: "PCD",
        extensions: &["pcd"],
        also_reads: &[],
        signature: Signature::FirstLine(&["# .PCD", "VERSION", "FIELDS"]),
    },
    // Before XYZ: a PTX file's lines are numbers too.
    FormatInfo {
        format: Format::Ptx,
        name: "PTX",
        extensions: &["ptx"],
        also_reads: &[],
        signature: Signature::PtxHeader,
    },
    FormatInfo {
        format: Format::Xyz,
        name: "XYZ/CSV",
        extensions: &["xyz", "csv", "txt"],
        also_reads: &["pts"],
        signature: Signature::Rows,
    },
];

impl Format {
    pub fn info(self) -> &'static FormatInfo {
        FORMATS
            .iter()
            .find(|f| f.format == self)
            .expect("every format is listed")
    }

    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// The format a file name's extension says (any case), if any.
    pub fn by_extension(name: &str, reading: bool) -> Option<&'static FormatInfo> {
        let ext = extension(name);
        FORMATS.iter().find(|f| {
            f.extensions.contains(&ext.as_str())
                || (reading && f.also_reads.contains(&ext.as_str()))
        })
    }

    /// The formats as a user reads them listed: "PLY, LAS/LAZ, E57, PCD, XYZ/CSV/TXT".
    pub fn list() -> String {
        FORMATS
            .iter()
            .map(|f| f.extensions.join("/").to_ascii_uppercase())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Every extension a scan may have, for a file picker: ".ply,.las,…".
    pub fn accept() -> String {
        FORMATS
            .iter()
            .flat_map(|f| f.extensions.iter().chain(f.also_reads))
            .map(|e| format!(".{e}"))
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// A file name's extension, lower case ("" when it has none).
pub(crate) fn extension(name: &str) -> String {
    name.rsplit_once('.')
        .map(|(_, e)| e.to_ascii_lowercase())
        .unwrap_or_default()
}

/// The format of a file from its first bytes; `name` only words the message when nothing matches.
pub fn detect(head: &[u8], name: &str) -> Result<Format, FormatError> {
    if let Some(f) = FORMATS.iter().find(|f| f.signature.matches(head)) {
        return Ok(f.format);
    }
    Err(FormatError::Unknown(
        match Format::by_extension(name, true) {
            Some(f) => format!(
                "the file is named .{} but is not {}",
                extension(name),
                f.expected()
            ),
            None => format!(
                "not a point-cloud format tankseg reads ({})",
                Format::list()
            ),
        },
    ))
}
