//! The NumPy `.npy` array format (versions 1.0 to 3.0), enough for numeric matrices.
//!
//! Reads little- and big-endian floats, signed and unsigned integers and booleans, in C or
//! Fortran order, into row-major `f64`; writes `<f8` and `<i8` arrays in C order with a version
//! 1.0 header padded to 64 bytes, as `numpy.save` does. Errors are plain messages; the caller
//! names the file.

/// An array read from a `.npy` file, converted to `f64`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Array {
    pub shape: Vec<usize>,
    pub data: Vec<f64>,
    /// The dtype as written in the file (`<f8`).
    pub descr: String,
    /// The dtype is an integer or boolean type.
    pub integer: bool,
}

const MAGIC: &[u8] = b"\x93NUMPY";

#[derive(Debug, Clone, Copy)]
enum Kind {
    Float,
    Int,
    Uint,
    Bool,
}

/// Parse a whole `.npy` file.
pub(crate) fn parse(bytes: &[u8]) -> Result<Array, String> {
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not a NumPy .npy file (it does not start with \\x93NUMPY)".into());
    }
    let (header_start, header_len) = match bytes.get(6) {
        Some(1) => (
            10,
            bytes
                .get(8..10)
                .map(|b| usize::from(u16::from_le_bytes([b[0], b[1]]))),
        ),
        Some(2 | 3) => (
            12,
            bytes
                .get(8..12)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize),
        ),
        Some(v) => {
            return Err(format!(
                "unsupported .npy format version {v}: expected 1, 2 or 3"
            ))
        }
        None => return Err("the file ends inside the .npy preamble".into()),
    };
    let header_len = header_len.ok_or("the file ends inside the .npy preamble")?;
    let header = bytes
        .get(header_start..header_start + header_len)
        .ok_or("the file ends inside the .npy header")?;
    let header = std::str::from_utf8(header).map_err(|_| "the .npy header is not text")?;

    let descr = quoted_value(header, "descr").ok_or_else(|| {
        format!(
            "the .npy header has no simple 'descr' (dtype): {}",
            header.trim()
        )
    })?;
    let fortran = match value_after(header, "fortran_order") {
        Some(v) if v.starts_with("True") => true,
        Some(v) if v.starts_with("False") => false,
        _ => return Err("the .npy header has no 'fortran_order'".into()),
    };
    let shape = parse_shape(header)?;

    let (little, kind, size) = parse_descr(&descr)?;
    let count = shape.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d));
    let count = count.ok_or("the .npy shape is too large")?;
    let data_bytes = &bytes[header_start + header_len..];
    let needed = count
        .checked_mul(size)
        .ok_or("the .npy shape is too large")?;
    if data_bytes.len() < needed {
        return Err(format!(
            "the file is truncated: shape {} of {descr} needs {needed} bytes of data, found {}",
            shape_text(&shape),
            data_bytes.len()
        ));
    }
    if data_bytes.len() > needed {
        return Err(format!(
            "{} unexpected bytes after the data of shape {} ({descr})",
            data_bytes.len() - needed,
            shape_text(&shape)
        ));
    }

    let mut data: Vec<f64> = data_bytes
        .chunks_exact(size)
        .map(|c| decode(c, little, kind))
        .collect();
    if fortran && shape.len() == 2 {
        let (rows, cols) = (shape[0], shape[1]);
        let column_major = std::mem::take(&mut data);
        data = (0..rows * cols)
            .map(|k| column_major[(k % cols) * rows + k / cols])
            .collect();
    } else if fortran && shape.len() > 2 {
        return Err("Fortran-order arrays of more than 2 dimensions are not supported".into());
    }
    Ok(Array {
        shape,
        data,
        descr,
        integer: !matches!(kind, Kind::Float),
    })
}

/// `(536, 9)`-style text of a shape.
pub(crate) fn shape_text(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A C-order `<f8` array file.
pub(crate) fn write_f64(shape: &[usize], data: &[f64]) -> Vec<u8> {
    let mut out = header("<f8", shape);
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// A C-order `<i8` array file.
pub(crate) fn write_i64(shape: &[usize], data: &[i64]) -> Vec<u8> {
    let mut out = header("<i8", shape);
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

fn header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let mut dict = format!(
        "{{'descr': '{descr}', 'fortran_order': False, 'shape': {}, }}",
        shape_text(shape)
    );
    // Magic (6) + version (2) + length (2) + dict + '\n' is padded to a multiple of 64.
    let unpadded = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    dict.push('\n');
    let mut out = Vec::with_capacity(10 + dict.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    // The padded dict of a 2-D shape is far below u16::MAX.
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

fn value_after<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let start = header
        .find(&format!("'{key}'"))
        .or_else(|| header.find(&format!("\"{key}\"")))?;
    let rest = &header[start + key.len() + 2..];
    Some(rest.trim_start().strip_prefix(':')?.trim_start())
}

fn quoted_value(header: &str, key: &str) -> Option<String> {
    let v = value_after(header, key)?;
    let quote = v.chars().next().filter(|c| *c == '\'' || *c == '"')?;
    let end = v[1..].find(quote)?;
    Some(v[1..1 + end].to_string())
}

fn parse_shape(header: &str) -> Result<Vec<usize>, String> {
    let v = value_after(header, "shape").ok_or("the .npy header has no 'shape'")?;
    let inner = v
        .strip_prefix('(')
        .and_then(|s| s.split(')').next())
        .ok_or("the .npy 'shape' is not a tuple")?;
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.trim_end_matches('L')
                .parse::<usize>()
                .map_err(|_| format!("the .npy 'shape' has a bad dimension '{s}'"))
        })
        .collect()
}

fn parse_descr(descr: &str) -> Result<(bool, Kind, usize), String> {
    let unsupported = || {
        format!(
            "unsupported dtype '{descr}': expected a float, integer or boolean type \
             such as '<f2', '<f8' or '<i8'"
        )
    };
    let mut chars = descr.chars();
    let (little, rest) = match chars.next() {
        Some('<' | '|' | '=') => (true, chars.as_str()),
        Some('>') => (false, chars.as_str()),
        _ => (true, descr),
    };
    let (kind, size) = rest.split_at(rest.len().min(1));
    let kind = match kind {
        "f" => Kind::Float,
        "i" => Kind::Int,
        "u" => Kind::Uint,
        "b" => Kind::Bool,
        _ => return Err(unsupported()),
    };
    let size: usize = size.parse().map_err(|_| unsupported())?;
    let ok = match kind {
        Kind::Float => matches!(size, 2 | 4 | 8),
        Kind::Int | Kind::Uint => matches!(size, 1 | 2 | 4 | 8),
        Kind::Bool => size == 1,
    };
    if ok {
        Ok((little, kind, size))
    } else {
        Err(unsupported())
    }
}

/// An IEEE 754 binary16 (NumPy `<f2`) value, exactly: every half is a float64.
fn half_to_f64(h: u16) -> f64 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let frac = f64::from(h & 0x3ff);
    match exp {
        0 => sign * frac * 2f64.powi(-24),
        31 if frac == 0.0 => sign * f64::INFINITY,
        31 => f64::NAN,
        _ => sign * (1.0 + frac / 1024.0) * 2f64.powi(exp - 15),
    }
}

fn decode(c: &[u8], little: bool, kind: Kind) -> f64 {
    let mut b = [0u8; 8];
    let n = c.len();
    if little {
        b[..n].copy_from_slice(c);
    } else {
        for (i, v) in c.iter().rev().enumerate() {
            b[i] = *v;
        }
    }
    // `b` now holds the value little-endian in its first n bytes.
    let sign_extend = |raw: u64, bits: u32| -> i64 {
        let shift = 64 - bits;
        ((raw << shift) as i64) >> shift
    };
    let raw = u64::from_le_bytes(b);
    match (kind, n) {
        (Kind::Float, 2) => half_to_f64(u16::from_le_bytes([b[0], b[1]])),
        (Kind::Float, 4) => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        (Kind::Float, _) => f64::from_le_bytes(b),
        (Kind::Int, _) => sign_extend(raw, 8 * n as u32) as f64,
        (Kind::Uint | Kind::Bool, _) => raw as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_what_numpy_writes() {
        // numpy.save of np.zeros((2, 3)) starts with this exact 128-byte header.
        let bytes = write_f64(&[2, 3], &[0.0; 6]);
        let header = std::str::from_utf8(&bytes[10..128]).expect("text");
        assert_eq!(
            header.trim_end(),
            "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"
        );
        assert_eq!(bytes.len(), 128 + 48);
        assert_eq!(bytes[127], b'\n');
    }

    #[test]
    fn round_trips_values_bit_exactly() {
        let data = [0.1, -2.5e-300, f64::MAX, 1.0 / 3.0, -0.0, 7.0];
        let back = parse(&write_f64(&[3, 2], &data)).expect("parses");
        assert_eq!(back.shape, vec![3, 2]);
        for (a, b) in data.iter().zip(&back.data) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        let ints = parse(&write_i64(&[2, 2], &[1, -2, 20, 8])).expect("parses");
        assert!(ints.integer);
        assert_eq!(ints.data, vec![1.0, -2.0, 20.0, 8.0]);
    }

    fn with_header(dict: &str, data: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        out.extend_from_slice(dict.as_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn reads_fortran_order_big_endian_and_small_ints() {
        // [[1, 2, 3], [4, 5, 6]] stored column by column as big-endian int16.
        let data: Vec<u8> = [1i16, 4, 2, 5, 3, 6]
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        let bytes = with_header(
            "{'descr': '>i2', 'fortran_order': True, 'shape': (2, 3), }\n",
            &data,
        );
        let a = parse(&bytes).expect("parses");
        assert_eq!(a.data, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let neg = with_header(
            "{'descr': '|i1', 'fortran_order': False, 'shape': (2,), }\n",
            &[0xff, 0x80],
        );
        assert_eq!(parse(&neg).expect("parses").data, vec![-1.0, -128.0]);
        let f4 = with_header(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }\n",
            &1.5f32.to_le_bytes(),
        );
        assert_eq!(parse(&f4).expect("parses").data, vec![1.5]);
        // float16: 1.5 is 0x3e00, -2 is 0xc000, the smallest subnormal 0x0001 = 2^-24.
        let mut f2 = with_header(
            "{'descr': '<f2', 'fortran_order': False, 'shape': (3,), }\n",
            &[],
        );
        f2.extend_from_slice(&[0x00, 0x3e, 0x00, 0xc0, 0x01, 0x00]);
        assert_eq!(
            parse(&f2).expect("parses").data,
            vec![1.5, -2.0, 2f64.powi(-24)]
        );
    }

    #[test]
    fn refuses_what_it_cannot_read() {
        assert!(parse(b"hello").unwrap_err().contains("not a NumPy"));
        let mut truncated = write_f64(&[2, 3], &[1.0; 6]);
        truncated.truncate(truncated.len() - 5);
        let e = parse(&truncated).unwrap_err();
        assert!(
            e.contains("truncated: shape (2, 3) of <f8 needs 48 bytes of data, found 43"),
            "{e}"
        );
        let complex = with_header(
            "{'descr': '<c16', 'fortran_order': False, 'shape': (0,), }\n",
            &[],
        );
        assert!(parse(&complex)
            .unwrap_err()
            .contains("unsupported dtype '<c16'"));
        let structured = with_header(
            "{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (0,), }\n",
            &[],
        );
        assert!(parse(&structured)
            .unwrap_err()
            .contains("no simple 'descr'"));
    }
}
