//! MATLAB `.mat` logs (level 5: what `save` writes with `-v6` or `-v7`, the
//! default), read with the `matfile` crate.
//!
//! The numeric arrays come from `matfile`; this module only lists the
//! file's variables (name, class, size, from each top-level element's
//! header) so that a mapping naming a text, cell, struct or object variable,
//! or one the file lacks, gets an error that says which, and checks that
//! the elements fill the file exactly, so that a truncated file is an error
//! rather than a file with its last variables missing (`matfile` stops
//! quietly at an incomplete element). Each variable is handed to `matfile`
//! on its own (the file's header and that one element, inflated when
//! compressed), so a variable it cannot read fails only when mapped.
//! `matfile` 0.5.0 refuses `int32` arrays stored as 32-bit integers (its
//! class table pairs `int32` with `uint32` data): such an element is handed
//! over labelled `int64`, which takes `int32` data and keeps every value.
//!
//! A v7.3 file is HDF5 behind a 512-byte MATLAB header: it is refused with
//! [`IngestError::Mat`] naming the version (save it again with
//! `save(file, '-v7')`), never read as something else. So is a level-4 file.

use std::io::Read;
use std::path::Path;

use crate::IngestError;

/// One variable of a `.mat` file as its element header describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct MatVariable {
    pub name: String,
    /// MATLAB's class of the array (`double`, `char`, `cell`, ...).
    pub class: &'static str,
    /// Size, rows first.
    pub dims: Vec<usize>,
    pub complex: bool,
    /// Stored as a compressed element (`-v7`).
    pub compressed: bool,
    /// The element (tag and data, uncompressed) as `matfile` reads it.
    element: Vec<u8>,
}

impl MatVariable {
    /// A numeric (or logical) dense array, the only kind a channel can be.
    pub fn is_numeric(&self) -> bool {
        matches!(
            self.class,
            "double"
                | "single"
                | "int8"
                | "uint8"
                | "int16"
                | "uint16"
                | "int32"
                | "uint32"
                | "int64"
                | "uint64"
        )
    }

    /// `1x1000 double`, as MATLAB's `whos` says it.
    pub fn describe(&self) -> String {
        let dims: Vec<String> = self.dims.iter().map(|d| d.to_string()).collect();
        let complex = if self.complex { " complex" } else { "" };
        format!("{} {}{}", dims.join("x"), self.class, complex)
    }
}

/// A level-5 `.mat` file: its header text, its variables and the numeric
/// arrays.
#[derive(Debug, Clone)]
pub struct MatLog {
    /// The 116-byte descriptive text (`MATLAB 5.0 MAT-file, Platform: ...`).
    pub header: String,
    pub variables: Vec<MatVariable>,
    header_bytes: Vec<u8>,
    big_endian: bool,
}

fn class_name(class: u8) -> &'static str {
    match class {
        1 => "cell",
        2 => "struct",
        3 => "object",
        4 => "char",
        5 => "sparse",
        6 => "double",
        7 => "single",
        8 => "int8",
        9 => "uint8",
        10 => "int16",
        11 => "uint16",
        12 => "int32",
        13 => "uint32",
        14 => "int64",
        15 => "uint64",
        16 => "function_handle",
        17 => "opaque",
        _ => "unknown",
    }
}

/// Reads and checks a level-5 `.mat` file.
pub fn read_mat(path: &Path) -> Result<MatLog, IngestError> {
    let bytes = std::fs::read(path).map_err(|source| IngestError::Io {
        file: path.to_path_buf(),
        trial: crate::error::TrialName(None),
        source,
    })?;
    parse_mat(&bytes, path)
}

/// [`read_mat`] on bytes; `path` names the file in errors.
pub fn parse_mat(bytes: &[u8], path: &Path) -> Result<MatLog, IngestError> {
    let err = |field: &str, detail: String| IngestError::Mat {
        file: path.to_path_buf(),
        field: field.to_string(),
        detail,
    };
    if bytes.len() < 128 {
        return Err(err(
            "header",
            format!(
                "{} bytes: shorter than the 128-byte header of a level-5 MAT-file (truncated, or not a MAT-file)",
                bytes.len()
            ),
        ));
    }
    let big = match &bytes[126..128] {
        b"IM" => false,
        b"MI" => true,
        _ => {
            return Err(err(
                "header",
                "no `IM`/`MI` endian mark at byte 126: a level-4 MAT-file or not a MAT-file (save it with `save(file, '-v7')`)"
                    .into(),
            ));
        }
    };
    let u16_at = |o: usize| {
        let b = [bytes[o], bytes[o + 1]];
        if big {
            u16::from_be_bytes(b)
        } else {
            u16::from_le_bytes(b)
        }
    };
    let text = String::from_utf8_lossy(&bytes[..116])
        .trim_end_matches(['\0', ' '])
        .to_string();
    match u16_at(124) {
        0x0100 => {}
        0x0200 => {
            return Err(err(
                "header",
                format!(
                    "a MATLAB v7.3 MAT-file (HDF5; header `{text}`): not supported, save it again with `save(file, '-v7')`"
                ),
            ));
        }
        v => {
            return Err(err(
                "header",
                format!("version 0x{v:04x}: not a level-5 MAT-file (0x0100)"),
            ));
        }
    }
    let variables = list_variables(bytes, big, path)?;
    Ok(MatLog {
        header: text,
        variables,
        header_bytes: bytes[..128].to_vec(),
        big_endian: big,
    })
}

/// The top-level elements' headers, checking that they fill the file.
fn list_variables(bytes: &[u8], big: bool, path: &Path) -> Result<Vec<MatVariable>, IngestError> {
    let err = |field: String, detail: String| IngestError::Mat {
        file: path.to_path_buf(),
        field,
        detail,
    };
    let u32_of = |b: &[u8]| {
        let b = [b[0], b[1], b[2], b[3]];
        if big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        }
    };
    let mut vars = Vec::new();
    let mut at = 128;
    while at < bytes.len() {
        let field = format!("element {} at byte {at}", vars.len() + 1);
        if bytes.len() - at < 8 {
            return Err(err(
                field,
                format!(
                    "truncated: {} bytes left where an 8-byte element tag starts",
                    bytes.len() - at
                ),
            ));
        }
        let (kind, n) = (u32_of(&bytes[at..]), u32_of(&bytes[at + 4..]) as usize);
        let body = at + 8;
        if bytes.len() - body < n {
            return Err(err(
                field,
                format!(
                    "truncated: the element declares {n} bytes, the file has {} after its tag",
                    bytes.len() - body
                ),
            ));
        }
        let data = &bytes[body..body + n];
        let var = match kind {
            // miMATRIX
            14 => matrix_header(&bytes[at..body + n], big, false),
            // miCOMPRESSED: a zlib stream holding one miMATRIX element
            15 => {
                let mut element = Vec::new();
                libflate::zlib::Decoder::new(data)
                    .and_then(|mut d| d.read_to_end(&mut element))
                    .map_err(|e| err(field.clone(), format!("compressed element: {e}")))?;
                if element.len() < 8 || u32_of(&element) != 14 {
                    Err("a compressed element that holds no array".to_string())
                } else {
                    matrix_header(&element, big, true)
                }
            }
            k => Err(format!(
                "element type {k}, not an array (14) or compressed array (15)"
            )),
        }
        .map_err(|d| err(field.clone(), d))?;
        vars.push(var);
        // uncompressed elements are padded to 8 bytes (the last one may not be)
        at = if kind == 14 {
            (body + n.div_ceil(8) * 8).min(bytes.len())
        } else {
            body + n
        };
    }
    Ok(vars)
}

/// Class, size and name from the first subelements of an array element
/// (its tag included).
fn matrix_header(element: &[u8], big: bool, compressed: bool) -> Result<MatVariable, String> {
    let d = element.get(8..).unwrap_or_default();
    let short = || "the array's header is cut short".to_string();
    let u32_at = |o: usize| -> Result<u32, String> {
        let b = d.get(o..o + 4).ok_or_else(short)?;
        let b = [b[0], b[1], b[2], b[3]];
        Ok(if big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    };
    // array flags: tag (miUINT32, 8 bytes), flags word, nzmax
    let flags = u32_at(8)?;
    let class = class_name((flags & 0xff) as u8);
    let complex = flags & 0x0800 != 0;
    // dimensions: miINT32 tag, then ndims values padded to 8 bytes
    let nd = u32_at(20)? as usize;
    let dims: Vec<usize> = (0..nd / 4)
        .map(|i| u32_at(24 + 4 * i).map(|v| v as usize))
        .collect::<Result<_, _>>()?;
    let at = 24 + nd.div_ceil(8) * 8;
    // name: a small element (size in the upper half of the tag) or a full one
    let tag = u32_at(at)?;
    let (len, start) = if tag >> 16 != 0 {
        ((tag >> 16) as usize, at + 4)
    } else {
        (u32_at(at + 4)? as usize, at + 8)
    };
    let name = d.get(start..start + len).ok_or_else(short)?;
    Ok(MatVariable {
        name: String::from_utf8_lossy(name).into_owned(),
        class,
        dims,
        complex,
        compressed,
        element: element.to_vec(),
    })
}

/// A variable reference of a mapping: `name` (a vector) or `name(:,k)` (the
/// k-th column of a matrix, 1-based, as MATLAB indexes it).
fn parse_ref(r: &str) -> (&str, Option<usize>) {
    if let Some(open) = r.find("(:,")
        && let Some(k) = r[open + 3..].strip_suffix(')')
        && let Ok(k) = k.trim().parse::<usize>()
    {
        return (r[..open].trim(), Some(k));
    }
    (r.trim(), None)
}

impl MatLog {
    /// The values of `reference` (`name` or `name(:,k)`) as f64; the error
    /// says why a variable cannot be a channel.
    pub fn column(&self, reference: &str) -> Result<Vec<f64>, String> {
        let (name, col) = parse_ref(reference);
        let Some(var) = self.variables.iter().find(|v| v.name == name) else {
            let names: Vec<String> = self
                .variables
                .iter()
                .map(|v| format!("{} ({})", v.name, v.describe()))
                .collect();
            return Err(format!(
                "no such variable in the file (it has {})",
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ));
        };
        if !var.is_numeric() {
            return Err(format!(
                "is a {}, not a numeric array: a channel needs numbers{}",
                var.describe(),
                if var.class == "opaque" || var.class == "object" {
                    " (a MATLAB object such as a timeseries or a Simulink Dataset: save its Time and Data arrays)"
                } else {
                    ""
                }
            ));
        }
        if var.complex {
            return Err(format!(
                "is {}: a channel needs real numbers",
                var.describe()
            ));
        }
        let mut file = self.header_bytes.clone();
        let start = file.len();
        file.extend_from_slice(&var.element);
        if var.class == "int32" {
            // the class byte of the array flags (see the module's note)
            let class_at = start + 16 + if self.big_endian { 3 } else { 0 };
            file[class_at] = 14;
        }
        file.resize(file.len().div_ceil(8) * 8, 0);
        let parsed = matfile::MatFile::parse(&file[..])
            .map_err(|e| format!("{}: matfile cannot read it ({e}: {e:?})", var.describe()))?;
        let array = parsed
            .find_by_name(name)
            .ok_or_else(|| format!("{} could not be read by matfile", var.describe()))?;
        let all = numeric(array.data());
        let size = array.size();
        let rows = size.first().copied().unwrap_or(0);
        let cols: usize = size.iter().skip(1).product();
        match col {
            None if rows == 1 || cols == 1 => Ok(all),
            None => Err(format!(
                "is a {}: name one column as `{name}(:,k)`",
                var.describe()
            )),
            Some(k) if size.len() == 2 && (1..=cols).contains(&k) => {
                // column-major: column k is one contiguous run of rows
                Ok(all[(k - 1) * rows..k * rows].to_vec())
            }
            Some(k) => Err(format!("is a {}: it has no column {k}", var.describe())),
        }
    }
}

fn numeric(d: &matfile::NumericData) -> Vec<f64> {
    use matfile::NumericData as N;
    fn conv<T: Copy + Into<f64>>(v: &[T]) -> Vec<f64> {
        v.iter().map(|&x| x.into()).collect()
    }
    match d {
        N::Int8 { real, .. } => conv(real),
        N::UInt8 { real, .. } => conv(real),
        N::Int16 { real, .. } => conv(real),
        N::UInt16 { real, .. } => conv(real),
        N::Int32 { real, .. } => conv(real),
        N::UInt32 { real, .. } => conv(real),
        // 64-bit integers beyond 2^53 lose their last digits, as in MATLAB's double()
        N::Int64 { real, .. } => real.iter().map(|&x| x as f64).collect(),
        N::UInt64 { real, .. } => real.iter().map(|&x| x as f64).collect(),
        N::Single { real, .. } => conv(real),
        N::Double { real, .. } => real.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_column_reference_is_a_name_or_a_matlab_column() {
        assert_eq!(parse_ref("force"), ("force", None));
        assert_eq!(parse_ref("data(:,3)"), ("data", Some(3)));
        assert_eq!(parse_ref("data(:, 2)"), ("data", Some(2)));
        // not a column reference: taken as a name, which then does not exist
        assert_eq!(parse_ref("data(2,:)"), ("data(2,:)", None));
    }

    #[test]
    fn short_or_foreign_headers_are_named() {
        let p = Path::new("x.mat");
        let e = parse_mat(b"MATLAB", p).unwrap_err().to_string();
        assert!(e.contains("shorter than the 128-byte header"), "{e}");
        let mut h = vec![b' '; 128];
        let e = parse_mat(&h, p).unwrap_err().to_string();
        assert!(e.contains("level-4"), "{e}");
        h[126..128].copy_from_slice(b"IM");
        h[124..126].copy_from_slice(&0x0200u16.to_le_bytes());
        let e = parse_mat(&h, p).unwrap_err().to_string();
        assert!(e.contains("v7.3") && e.contains("HDF5"), "{e}");
        h[124..126].copy_from_slice(&0x0100u16.to_le_bytes());
        // a header and nothing else: a file with no variables
        assert!(parse_mat(&h, p).unwrap().variables.is_empty());
        h.extend_from_slice(&[14, 0, 0, 0, 200, 0]);
        let e = parse_mat(&h, p).unwrap_err().to_string();
        assert!(e.contains("truncated") && e.contains("element 1"), "{e}");
    }
}
