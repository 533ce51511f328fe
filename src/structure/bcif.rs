//! BinaryCIF (https://github.com/molstar/BinaryCIF): the MessagePack
//! container and the column encodings, decoded into [`Column`]s of the first
//! data block's `_atom_site` category (the block the mmCIF path reads) for
//! `bcif_atoms.rs`.
//!
//! Every decoding step checks its input (types, lengths, indices, UTF-8
//! boundaries) and reports where it failed. Output sizes are never taken on
//! trust: every step but RunLength makes at most one value per input value
//! or byte, and RunLength output is charged against the load limit
//! (`LoadLimits::max_bytes`, the limit on decompressed text) before it is
//! allocated.

use std::borrow::Cow;

use rmpv::ValueRef;

use crate::error::{BinaryCifProblem as P, StructureError};

/// Nesting of a BinaryCIF document: file, blocks, categories, columns,
/// data, encodings, a StringArray's inner encodings; far below this.
const MAX_DEPTH: usize = 32;

/// MessagePack values a BinaryCIF document may hold. Its bulk data is in
/// binaries, so real files hold few (1BD2, 70 categories: 20 000); the cap
/// keeps a document of tiny values (32 bytes each once parsed) from taking
/// memory far beyond its size.
const MAX_VALUES: usize = 1_000_000;

/// Whether `data` is BinaryCIF: a MessagePack map whose first key is one of
/// the file's keys (writers order `encoder`, `version` and `dataBlocks`
/// differently). No text format starts with a map marker byte.
pub fn is_binary_cif(data: &[u8]) -> bool {
    let rest = match data.first() {
        Some(0x80..=0x8f) => data.get(1..),
        Some(0xde) => data.get(3..),
        Some(0xdf) => data.get(5..),
        _ => None,
    };
    let key = rest.and_then(|r| match r.split_first()? {
        (m @ 0xa0..=0xbf, r) => r.get(..usize::from(m & 0x1f)),
        (0xd9, r) => r.get(1..1 + usize::from(*r.first()?)),
        _ => None,
    });
    matches!(key, Some(b"encoder" | b"version" | b"dataBlocks"))
}

/// Reads the atoms of a BinaryCIF file (decompressed); returns the PDB and
/// its count of non-fatal warnings, as `parse_with_pdbtbx` does for text.
pub(super) fn read(
    data: &[u8],
    source: &str,
    max_bytes: usize,
) -> Result<(pdbtbx::PDB, usize), StructureError> {
    let doc = parse_document(data, source)?;
    let no_atoms = |detail: &str| StructureError::NoAtoms {
        source_name: source.to_string(),
        detail: detail.to_string(),
    };
    let mut site = Category::atom_site(&doc, source, max_bytes)?
        .ok_or_else(|| no_atoms("the first data block has no _atom_site category"))?;
    if site.rows == 0 {
        return Err(no_atoms("the _atom_site category has no rows"));
    }
    super::bcif_atoms::build(&mut site)
}

/// Parses the whole input as one MessagePack value (borrowing its strings
/// and binaries).
fn parse_document<'a>(data: &'a [u8], source: &str) -> Result<ValueRef<'a>, StructureError> {
    let mut rest = data;
    let fail = |p| StructureError::BinaryCif {
        source_name: source.to_string(),
        at: "document".into(),
        problem: p,
    };
    if !within_value_cap(data) {
        return Err(fail(P::Invalid(format!(
            "more than {MAX_VALUES} MessagePack values; BinaryCIF keeps its data in binaries"
        ))));
    }
    let doc = rmpv::decode::read_value_ref_with_max_depth(&mut rest, MAX_DEPTH)
        .map_err(|e| fail(P::MessagePack(e.to_string())))?;
    if !rest.is_empty() {
        return Err(fail(P::MessagePack(format!(
            "{} bytes after the end of the document",
            rest.len()
        ))));
    }
    Ok(doc)
}

/// Whether the MessagePack document in `data` holds at most [`MAX_VALUES`]
/// values, counted from the markers without building anything. A malformed
/// document passes: the parser names its problem.
fn within_value_cap(data: &[u8]) -> bool {
    use rmp::Marker as M;
    let mut rest = data;
    let mut pending = 1usize;
    let mut seen = 0usize;
    // The big-endian length of `n` bytes after the marker.
    let len = |rest: &[u8], n: usize| {
        rest.get(..n)
            .map(|b| b.iter().fold(0usize, |acc, &x| acc << 8 | usize::from(x)))
    };
    while pending > 0 {
        seen += 1;
        if seen.saturating_add(pending) > MAX_VALUES + 1 {
            return false;
        }
        pending -= 1;
        let Some((&byte, after)) = rest.split_first() else {
            return true;
        };
        rest = after;
        // (bytes of length field, payload bytes, values it contains)
        let (field, payload, values): (usize, usize, usize) = match M::from_u8(byte) {
            M::FixPos(_) | M::FixNeg(_) | M::Null | M::True | M::False | M::Reserved => (0, 0, 0),
            M::U8 | M::I8 => (0, 1, 0),
            M::U16 | M::I16 => (0, 2, 0),
            M::U32 | M::I32 | M::F32 => (0, 4, 0),
            M::U64 | M::I64 | M::F64 => (0, 8, 0),
            M::FixStr(n) => (0, usize::from(n), 0),
            M::Str8 | M::Bin8 => (1, len(rest, 1).unwrap_or(0), 0),
            M::Str16 | M::Bin16 => (2, len(rest, 2).unwrap_or(0), 0),
            M::Str32 | M::Bin32 => (4, len(rest, 4).unwrap_or(0), 0),
            M::FixExt1 => (0, 2, 0),
            M::FixExt2 => (0, 3, 0),
            M::FixExt4 => (0, 5, 0),
            M::FixExt8 => (0, 9, 0),
            M::FixExt16 => (0, 17, 0),
            M::Ext8 => (1, len(rest, 1).unwrap_or(0) + 1, 0),
            M::Ext16 => (2, len(rest, 2).unwrap_or(0) + 1, 0),
            M::Ext32 => (4, len(rest, 4).unwrap_or(0) + 1, 0),
            M::FixArray(n) => (0, 0, usize::from(n)),
            M::Array16 => (2, 0, len(rest, 2).unwrap_or(0)),
            M::Array32 => (4, 0, len(rest, 4).unwrap_or(0)),
            M::FixMap(n) => (0, 0, 2 * usize::from(n)),
            M::Map16 => (2, 0, 2 * len(rest, 2).unwrap_or(0)),
            M::Map32 => (4, 0, 2 * len(rest, 4).unwrap_or(0)),
        };
        pending = pending.saturating_add(values);
        match rest.get(field.saturating_add(payload)..) {
            Some(r) => rest = r,
            None => return true,
        }
    }
    true
}

/// Why decoding failed: a problem in the file, or the memory budget.
pub(super) enum Fail {
    Bad(P),
    OverBudget,
}

impl From<P> for Fail {
    fn from(p: P) -> Fail {
        Fail::Bad(p)
    }
}

/// A failure and where in the file it happened.
pub(super) struct Failure {
    at: String,
    fail: Fail,
}

type Located<T> = Result<T, Failure>;

trait At<T> {
    fn at(self, at: impl FnOnce() -> String) -> Located<T>;
}

impl<T, E: Into<Fail>> At<T> for Result<T, E> {
    fn at(self, at: impl FnOnce() -> String) -> Located<T> {
        self.map_err(|e| Failure {
            at: at(),
            fail: e.into(),
        })
    }
}

/// Bytes that RunLength output may still take (see the module comment).
struct Budget {
    left: usize,
}

impl Budget {
    fn take(&mut self, values: usize) -> Result<(), Fail> {
        let bytes = values
            .checked_mul(size_of::<i64>())
            .ok_or(Fail::OverBudget)?;
        self.left = self.left.checked_sub(bytes).ok_or(Fail::OverBudget)?;
        Ok(())
    }
}

type Map<'v> = &'v [(ValueRef<'v>, ValueRef<'v>)];

/// What a MessagePack value is, for "expected …, found …".
fn kind(v: &ValueRef) -> String {
    match v {
        ValueRef::Nil => "nil".into(),
        ValueRef::Boolean(_) => "a boolean".into(),
        ValueRef::Integer(i) => format!("the integer {i}"),
        ValueRef::F32(_) | ValueRef::F64(_) => "a float".into(),
        ValueRef::String(s) => match s.as_str() {
            Some(s) => format!("the string {:?}", s.chars().take(40).collect::<String>()),
            None => "a string that is not UTF-8".into(),
        },
        ValueRef::Binary(_) => "binary data".into(),
        ValueRef::Array(_) => "an array".into(),
        ValueRef::Map(_) => "a map".into(),
        ValueRef::Ext(..) => "an extension value".into(),
    }
}

/// `map[key]`; a nil value counts as absent (writers store absent masks so).
fn field<'v>(map: Map<'v>, key: &str) -> Option<&'v ValueRef<'v>> {
    map.iter()
        .find(|(k, _)| matches!(k, ValueRef::String(s) if s.as_str() == Some(key)))
        .map(|(_, v)| v)
        .filter(|v| !matches!(v, ValueRef::Nil))
}

fn expect<'v, T>(
    v: &'v ValueRef<'v>,
    name: &str,
    expected: &'static str,
    get: impl FnOnce(&'v ValueRef<'v>) -> Option<T>,
) -> Result<T, P> {
    get(v).ok_or_else(|| P::WrongType {
        field: name.to_string(),
        expected,
        found: kind(v),
    })
}

fn get<'v, T>(
    map: Map<'v>,
    key: &str,
    expected: &'static str,
    read: impl FnOnce(&'v ValueRef<'v>) -> Option<T>,
) -> Result<T, P> {
    let v = field(map, key).ok_or_else(|| P::Missing(format!("`{key}`")))?;
    expect(v, key, expected, read)
}

fn as_map<'v>(v: &'v ValueRef<'v>) -> Option<Map<'v>> {
    match v {
        ValueRef::Map(m) => Some(m),
        _ => None,
    }
}

fn as_array<'v>(v: &'v ValueRef<'v>) -> Option<&'v [ValueRef<'v>]> {
    match v {
        ValueRef::Array(a) => Some(a),
        _ => None,
    }
}

fn as_str<'v>(v: &'v ValueRef<'v>) -> Option<&'v str> {
    match v {
        ValueRef::String(s) => s.as_str(),
        _ => None,
    }
}

fn as_bytes<'v>(v: &'v ValueRef<'v>) -> Option<&'v [u8]> {
    match v {
        ValueRef::Binary(b) => Some(b),
        _ => None,
    }
}

fn as_int(v: &ValueRef) -> Option<i64> {
    match v {
        ValueRef::Integer(i) => i.as_i64(),
        _ => None,
    }
}

fn as_count(v: &ValueRef) -> Option<usize> {
    as_int(v).and_then(|i| usize::try_from(i).ok())
}

fn as_float(v: &ValueRef) -> Option<f64> {
    match v {
        ValueRef::Integer(i) => i.as_f64(),
        ValueRef::F32(f) => Some(f64::from(*f)),
        ValueRef::F64(f) => Some(*f),
        _ => None,
    }
}

fn as_bool(v: &ValueRef) -> Option<bool> {
    match v {
        ValueRef::Boolean(b) => Some(*b),
        _ => None,
    }
}

/// A step's array: raw bytes until a ByteArray step types them.
#[derive(Debug)]
enum Array<'v> {
    Bytes(&'v [u8]),
    Int(Vec<i64>),
    Float(Vec<f64>),
    Str(Strings<'v>),
}

impl Array<'_> {
    fn len(&self) -> usize {
        match self {
            Array::Bytes(b) => b.len(),
            Array::Int(v) => v.len(),
            Array::Float(v) => v.len(),
            Array::Str(s) => s.index.len(),
        }
    }

    fn what(&self) -> &'static str {
        match self {
            Array::Bytes(_) => "untyped bytes",
            Array::Int(_) => "integers",
            Array::Float(_) => "floats",
            Array::Str(_) => "strings",
        }
    }
}

/// A StringArray: the distinct strings and, per row, an index into them
/// (-1: no value).
#[derive(Debug)]
struct Strings<'v> {
    table: Vec<&'v str>,
    index: Vec<i64>,
}

/// BinaryCIF data types (ByteArray `type`, `srcType`).
#[derive(Clone, Copy)]
enum Type {
    I8,
    I16,
    I32,
    U8,
    U16,
    U32,
    F32,
    F64,
}

impl Type {
    fn from_code(code: i64) -> Result<Type, P> {
        Ok(match code {
            1 => Type::I8,
            2 => Type::I16,
            3 => Type::I32,
            4 => Type::U8,
            5 => Type::U16,
            6 => Type::U32,
            32 => Type::F32,
            33 => Type::F64,
            _ => {
                return Err(P::Invalid(format!(
                    "data type {code} is not a BinaryCIF type (1-6: integers, 32/33: floats)"
                )));
            }
        })
    }

    /// Whether floats of this (FixedPoint/IntervalQuantization `srcType`)
    /// type are single precision.
    fn single_float(code: i64) -> Result<bool, P> {
        match Type::from_code(code)? {
            Type::F32 => Ok(true),
            Type::F64 => Ok(false),
            _ => Err(P::Invalid(format!(
                "srcType {code} is not a float type (32 or 33)"
            ))),
        }
    }
}

/// One decoded column of a category, typed by its encoding.
pub(super) struct Column<'v> {
    /// `_category.field`, for errors.
    pub(super) name: String,
    values: Array<'v>,
    /// Per row: 0 value present, 1 `.` (inapplicable), 2 `?` (unknown).
    mask: Option<Vec<i64>>,
}

impl<'v> Column<'v> {
    fn present(&self, row: usize) -> bool {
        self.mask
            .as_ref()
            .is_none_or(|m| m.get(row).is_some_and(|&k| k == 0))
    }

    /// The value as text, as pdbtbx's mmCIF reader reads a value as text:
    /// numbers in their shortest form; `None` if masked or null.
    pub(super) fn text(&self, row: usize) -> Option<Cow<'v, str>> {
        if !self.present(row) {
            return None;
        }
        match &self.values {
            Array::Int(v) => v.get(row).map(|i| Cow::Owned(i.to_string())),
            Array::Float(v) => v.get(row).map(|f| Cow::Owned(f.to_string())),
            Array::Str(s) => {
                let i = usize::try_from(*s.index.get(row)?).ok()?;
                s.table.get(i).map(|t| Cow::Borrowed(*t))
            }
            Array::Bytes(_) => None,
        }
    }

    /// The value as a number; strings are parsed, as the mmCIF lexer reads
    /// a numeric value whatever its column.
    pub(super) fn number(&self, row: usize) -> Result<Option<f64>, P> {
        if !self.present(row) {
            return Ok(None);
        }
        match &self.values {
            Array::Int(v) => Ok(v.get(row).map(|&i| i as f64)),
            Array::Float(v) => Ok(v.get(row).copied()),
            Array::Str(_) => match self.text(row) {
                None => Ok(None),
                Some(t) => t
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| P::Invalid(format!("row {}: {t:?} is not a number", row + 1))),
            },
            Array::Bytes(_) => Ok(None),
        }
    }

    /// The value as an integer (a float or string must hold a whole number).
    pub(super) fn integer(&self, row: usize) -> Result<Option<i64>, P> {
        if let (true, Array::Int(v)) = (self.present(row), &self.values) {
            return Ok(v.get(row).copied());
        }
        match self.number(row)? {
            None => Ok(None),
            Some(f) if f.fract() == 0.0 && f.abs() < 9.0e15 => Ok(Some(f as i64)),
            Some(f) => Err(P::Invalid(format!(
                "row {}: {f} is not an integer",
                row + 1
            ))),
        }
    }
}

/// The `_atom_site` category of the first data block, its columns decoded
/// on request.
pub(super) struct Category<'v> {
    pub(super) source: &'v str,
    name: &'v str,
    pub(super) rows: usize,
    columns: &'v [ValueRef<'v>],
    budget: Budget,
    limit_bytes: usize,
}

impl<'v> Category<'v> {
    /// Finds `_atom_site` in the first data block (as the mmCIF path reads
    /// the first block); `None` if that block has no such category.
    pub(super) fn atom_site(
        doc: &'v ValueRef<'v>,
        source: &'v str,
        limit_bytes: usize,
    ) -> Result<Option<Category<'v>>, StructureError> {
        let fail = |f: Failure| failure(source, limit_bytes, f);
        let file = expect(doc, "file", "a map", as_map)
            .at(|| "document".into())
            .map_err(fail)?;
        let blocks = get(file, "dataBlocks", "an array", as_array)
            .at(|| "document".into())
            .map_err(fail)?;
        let Some(block) = blocks.first() else {
            return Ok(None);
        };
        let block = expect(block, "dataBlocks[0]", "a map", as_map)
            .at(|| "data block 1".into())
            .map_err(fail)?;
        let header = field(block, "header").and_then(as_str).unwrap_or("1");
        let at_block = || format!("data block {header}");
        let categories = get(block, "categories", "an array", as_array)
            .at(at_block)
            .map_err(fail)?;
        for (k, c) in categories.iter().enumerate() {
            let at = || format!("data block {header}, category {}", k + 1);
            let c = expect(c, "category", "a map", as_map)
                .at(at)
                .map_err(fail)?;
            let name = get(c, "name", "a string", as_str).at(at).map_err(fail)?;
            if name.trim_start_matches('_') != "atom_site" {
                continue;
            }
            let at = || format!("category {name}");
            return Ok(Some(Category {
                source,
                name,
                rows: get(c, "rowCount", "a row count", as_count)
                    .at(at)
                    .map_err(fail)?,
                columns: get(c, "columns", "an array", as_array)
                    .at(at)
                    .map_err(fail)?,
                budget: Budget { left: limit_bytes },
                limit_bytes,
            }));
        }
        Ok(None)
    }

    /// The decoded column `field`, `None` if the category has none; its
    /// length (and its mask's) must be the row count.
    pub(super) fn column(
        &mut self,
        field_name: &str,
    ) -> Result<Option<Column<'v>>, StructureError> {
        let name = format!("{}.{field_name}", self.name);
        let found = self.columns.iter().find_map(|c| {
            let map = as_map(c)?;
            (field(map, "name").and_then(as_str) == Some(field_name)).then_some(map)
        });
        let Some(map) = found else {
            return Ok(None);
        };
        let (source, limit, rows) = (self.source, self.limit_bytes, self.rows);
        let at = format!("column {name}");
        let at_mask = format!("column {name} mask");
        let decoded = (|| {
            let data = get(map, "data", "encoded data", Some).at(|| at.clone())?;
            let values = decode(data, &at, rows, &mut self.budget)?;
            let mask = match field(map, "mask") {
                None => None,
                Some(m) => match decode(m, &at_mask, rows, &mut self.budget)? {
                    Array::Int(v) => Some(v),
                    other => {
                        return Err(P::Invalid(format!(
                            "the mask decodes to {}, expected integers",
                            other.what()
                        )))
                        .at(|| at_mask.clone());
                    }
                },
            };
            for (len, what) in [
                (values.len(), &at),
                (mask.as_ref().map_or(rows, Vec::len), &at_mask),
            ] {
                if len != rows {
                    return Err(P::Length {
                        expected: rows,
                        found: len,
                    })
                    .at(|| what.clone());
                }
            }
            Ok((values, mask))
        })();
        let (values, mask) = decoded.map_err(|f| failure(source, limit, f))?;
        Ok(Some(Column { name, values, mask }))
    }

    /// The decoded column `field`, or an error naming it.
    pub(super) fn require(&mut self, field_name: &str) -> Result<Column<'v>, StructureError> {
        self.column(field_name)?.ok_or_else(|| {
            self.error(
                format!("category {}", self.name),
                P::Missing(format!(
                    "column `{field_name}` (the mmCIF path requires it too)"
                )),
            )
        })
    }

    pub(super) fn error(&self, at: String, problem: P) -> StructureError {
        StructureError::BinaryCif {
            source_name: self.source.to_string(),
            at,
            problem,
        }
    }
}

fn failure(source: &str, limit_bytes: usize, f: Failure) -> StructureError {
    match f.fail {
        Fail::Bad(problem) => StructureError::BinaryCif {
            source_name: source.to_string(),
            at: f.at,
            problem,
        },
        Fail::OverBudget => StructureError::TooLarge {
            source_name: source.to_string(),
            limit_bytes,
        },
    }
}

/// Decodes an encoded-data map (`data`, `encoding`) of at most `rows`
/// values.
fn decode<'v>(
    encoded: &'v ValueRef<'v>,
    at: &str,
    rows: usize,
    budget: &mut Budget,
) -> Located<Array<'v>> {
    let map = expect(encoded, "data", "a map", as_map).at(|| at.to_string())?;
    let bytes = get(map, "data", "binary data", as_bytes).at(|| at.to_string())?;
    let steps = get(map, "encoding", "an array", as_array).at(|| at.to_string())?;
    decode_steps(bytes, steps, at, rows, budget)
}

/// Applies `steps` last to first (the order they were encoded in, undone).
fn decode_steps<'v>(
    bytes: &'v [u8],
    steps: &'v [ValueRef<'v>],
    at: &str,
    max_len: usize,
    budget: &mut Budget,
) -> Located<Array<'v>> {
    let mut current = Array::Bytes(bytes);
    for (k, step) in steps.iter().enumerate().rev() {
        let numbered = || format!("{at}, encoding {} of {}", k + 1, steps.len());
        let map = expect(step, "encoding", "a map", as_map).at(numbered)?;
        let kind = get(map, "kind", "a string", as_str).at(numbered)?;
        let here = format!("{at}, encoding {} ({kind})", k + 1);
        current = apply(current, kind, map, &here, max_len, budget)?;
    }
    if let Array::Bytes(_) = current {
        return Err(P::Invalid(
            "no ByteArray encoding gives the data a type".into(),
        ))
        .at(|| at.to_string());
    }
    Ok(current)
}

fn ints<'v>(a: Array<'v>, kind: &str) -> Result<Vec<i64>, P> {
    match a {
        Array::Int(v) => Ok(v),
        other => Err(P::Invalid(format!(
            "{kind} applies to integers, but its input is {}",
            other.what()
        ))),
    }
}

fn bytes<'v>(a: Array<'v>, kind: &str) -> Result<&'v [u8], P> {
    match a {
        Array::Bytes(b) => Ok(b),
        other => Err(P::Invalid(format!(
            "{kind} applies to the raw bytes, but its input is {}",
            other.what()
        ))),
    }
}

/// One decoding step.
fn apply<'v>(
    input: Array<'v>,
    kind: &str,
    enc: Map<'v>,
    here: &str,
    max_len: usize,
    budget: &mut Budget,
) -> Located<Array<'v>> {
    let at = || here.to_string();
    let out = match kind {
        "ByteArray" => {
            let ty = get(enc, "type", "a data type code", as_int).and_then(Type::from_code);
            byte_array(bytes(input, kind).at(at)?, ty.at(at)?)
        }
        "FixedPoint" => {
            let factor = get(enc, "factor", "a number", as_float).at(at)?;
            let single = src_float(enc).at(at)?;
            fixed_point(ints(input, kind).at(at)?, factor, single)
        }
        "IntervalQuantization" => {
            let min = get(enc, "min", "a number", as_float).at(at)?;
            let max = get(enc, "max", "a number", as_float).at(at)?;
            let steps = get(enc, "numSteps", "an integer", as_int).at(at)?;
            let single = src_float(enc).at(at)?;
            interval_quantization(ints(input, kind).at(at)?, min, max, steps, single)
        }
        "RunLength" => {
            let size = get(enc, "srcSize", "a count", as_count).at(at)?;
            Ok(run_length(ints(input, kind).at(at)?, size, max_len, budget).at(at)?)
        }
        "Delta" => {
            let origin =
                field(enc, "origin").map_or(Ok(0), |v| expect(v, "origin", "an integer", as_int));
            delta(ints(input, kind).at(at)?, origin.at(at)?)
        }
        "IntegerPacking" => {
            let byte_count = get(enc, "byteCount", "an integer", as_int).at(at)?;
            let unsigned = get(enc, "isUnsigned", "a boolean", as_bool).at(at)?;
            let size = get(enc, "srcSize", "a count", as_count).at(at)?;
            integer_packing(ints(input, kind).at(at)?, byte_count, unsigned, size)
        }
        "StringArray" => {
            return string_array(bytes(input, kind).at(at)?, enc, here, max_len, budget);
        }
        other => Err(P::UnknownEncoding(other.to_string())),
    };
    out.at(at)
}

/// FixedPoint and IntervalQuantization `srcType`: float64 unless it says
/// float32.
fn src_float(enc: Map) -> Result<bool, P> {
    match field(enc, "srcType") {
        None => Ok(false),
        Some(v) => Type::single_float(expect(v, "srcType", "a data type code", as_int)?),
    }
}

/// Little-endian values of `ty` (the format's byte order on every platform).
fn byte_array(bytes: &[u8], ty: Type) -> Result<Array<'_>, P> {
    fn each<const N: usize, T>(bytes: &[u8], f: impl Fn([u8; N]) -> T) -> Result<Vec<T>, P> {
        if !bytes.len().is_multiple_of(N) {
            return Err(P::Invalid(format!(
                "{} bytes are not a whole number of {N}-byte values",
                bytes.len()
            )));
        }
        Ok(bytes
            .chunks_exact(N)
            .map(|c| {
                let mut a = [0u8; N];
                a.copy_from_slice(c);
                f(a)
            })
            .collect())
    }
    Ok(match ty {
        Type::I8 => Array::Int(each(bytes, |[b]: [u8; 1]| i64::from(b as i8))?),
        Type::U8 => Array::Int(each(bytes, |[b]: [u8; 1]| i64::from(b))?),
        Type::I16 => Array::Int(each(bytes, |a| i64::from(i16::from_le_bytes(a)))?),
        Type::U16 => Array::Int(each(bytes, |a| i64::from(u16::from_le_bytes(a)))?),
        Type::I32 => Array::Int(each(bytes, |a| i64::from(i32::from_le_bytes(a)))?),
        Type::U32 => Array::Int(each(bytes, |a| i64::from(u32::from_le_bytes(a)))?),
        Type::F32 => Array::Float(each(bytes, |a| f64::from(f32::from_le_bytes(a)))?),
        Type::F64 => Array::Float(each(bytes, f64::from_le_bytes)?),
    })
}

/// Rounds to single precision where the source type was float32.
fn as_source(v: f64, single: bool) -> f64 {
    if single { f64::from(v as f32) } else { v }
}

/// `value / factor`: a division, not molstar's multiplication by
/// `1 / factor`, so 12345 / 1000 is the double nearest 12.345, the value
/// the mmCIF text "12.345" parses to.
fn fixed_point(v: Vec<i64>, factor: f64, single: bool) -> Result<Array<'static>, P> {
    if !factor.is_finite() || factor == 0.0 {
        return Err(P::Invalid(format!(
            "factor {factor} is not a finite, non-zero number"
        )));
    }
    Ok(Array::Float(
        v.into_iter()
            .map(|i| as_source(i as f64 / factor, single))
            .collect(),
    ))
}

fn interval_quantization(
    v: Vec<i64>,
    min: f64,
    max: f64,
    steps: i64,
    single: bool,
) -> Result<Array<'static>, P> {
    if !(min.is_finite() && max.is_finite()) || steps < 2 {
        return Err(P::Invalid(format!(
            "min {min}, max {max}, numSteps {steps}: expected finite bounds and at least 2 steps"
        )));
    }
    let delta = (max - min) / (steps - 1) as f64;
    Ok(Array::Float(
        v.into_iter()
            .map(|i| as_source(min + delta * i as f64, single))
            .collect(),
    ))
}

/// (value, count) pairs expanded to `size` values.
fn run_length(
    v: Vec<i64>,
    size: usize,
    max_len: usize,
    budget: &mut Budget,
) -> Result<Array<'static>, Fail> {
    if !v.len().is_multiple_of(2) {
        return Err(P::Invalid(format!("{} values are not (value, count) pairs", v.len())).into());
    }
    if size > max_len {
        return Err(P::Invalid(format!(
            "srcSize {size} is more than the {max_len} values this column can hold"
        ))
        .into());
    }
    let mut total = 0usize;
    for pair in v.chunks_exact(2) {
        let count = usize::try_from(pair[1])
            .map_err(|_| P::Invalid(format!("negative repeat count {}", pair[1])))?;
        total = total.saturating_add(count);
    }
    if total != size {
        return Err(P::Length {
            expected: size,
            found: total,
        }
        .into());
    }
    budget.take(size)?;
    let mut out = Vec::with_capacity(size);
    for pair in v.chunks_exact(2) {
        out.extend(std::iter::repeat_n(pair[0], pair[1] as usize));
    }
    Ok(Array::Int(out))
}

fn delta(mut v: Vec<i64>, origin: i64) -> Result<Array<'static>, P> {
    let mut acc = origin;
    for x in &mut v {
        acc = acc
            .checked_add(*x)
            .ok_or_else(|| P::Invalid("the running sum overflows 64 bits".into()))?;
        *x = acc;
    }
    Ok(Array::Int(v))
}

/// Values split into 1- or 2-byte pieces: a piece at the type's limit
/// continues into the next one.
fn integer_packing(
    v: Vec<i64>,
    byte_count: i64,
    unsigned: bool,
    size: usize,
) -> Result<Array<'static>, P> {
    // As molstar: data already of the declared size was not packed.
    if v.len() == size {
        return Ok(Array::Int(v));
    }
    let (upper, lower) = match (byte_count, unsigned) {
        (1, true) => (0xff, None),
        (2, true) => (0xffff, None),
        (1, false) => (0x7f, Some(-0x80)),
        (2, false) => (0x7fff, Some(-0x8000)),
        _ => {
            return Err(P::Invalid(format!(
                "byteCount {byte_count}: expected 1 or 2"
            )));
        }
    };
    let mut out = Vec::with_capacity(size.min(v.len()));
    let mut pieces = v.iter();
    while let Some(&first) = pieces.next() {
        let (mut value, mut t) = (0i64, first);
        while t == upper || Some(t) == lower {
            value += t;
            t = *pieces
                .next()
                .ok_or_else(|| P::Invalid("the data ends inside a packed value".into()))?;
        }
        // Pieces at the limit are small; the last one may be anything.
        let total = value
            .checked_add(t)
            .ok_or_else(|| P::Invalid("a packed value overflows 64 bits".into()))?;
        out.push(total);
    }
    if out.len() != size {
        return Err(P::Length {
            expected: size,
            found: out.len(),
        });
    }
    Ok(Array::Int(out))
}

/// Distinct strings (`stringData` cut at `offsets`) and per-row indices.
fn string_array<'v>(
    data: &'v [u8],
    enc: Map<'v>,
    here: &str,
    max_len: usize,
    budget: &mut Budget,
) -> Located<Array<'v>> {
    let at = || here.to_string();
    let text = get(enc, "stringData", "a UTF-8 string", as_str).at(at)?;
    let offset_bytes = get(enc, "offsets", "binary data", as_bytes).at(at)?;
    let offset_steps = get(enc, "offsetEncoding", "an array", as_array).at(at)?;
    let data_steps = get(enc, "dataEncoding", "an array", as_array).at(at)?;
    let at_offsets = format!("{here} offsets");
    let offsets = decode_steps(offset_bytes, offset_steps, &at_offsets, usize::MAX, budget)?;
    let offsets = ints(offsets, "StringArray offsets").at(|| at_offsets.clone())?;
    let table = offsets
        .windows(2)
        .map(|w| {
            let cut = |o: i64| usize::try_from(o).ok();
            cut(w[0])
                .zip(cut(w[1]))
                .and_then(|(a, b)| text.get(a..b))
                .ok_or_else(|| {
                    P::Invalid(format!(
                        "offsets {}..{} do not cut the {}-byte string data at character boundaries",
                        w[0],
                        w[1],
                        text.len()
                    ))
                })
        })
        .collect::<Result<Vec<&str>, P>>()
        .at(|| at_offsets.clone())?;
    let at_data = format!("{here} indices");
    let index = decode_steps(data, data_steps, &at_data, max_len, budget)?;
    let index = ints(index, "StringArray indices").at(|| at_data.clone())?;
    if let Some(bad) = index.iter().find(|&&i| i < -1 || i >= table.len() as i64) {
        return Err(P::Invalid(format!(
            "index {bad} is outside the {} strings (-1: no value)",
            table.len()
        )))
        .at(|| at_data);
    }
    Ok(Array::Str(Strings { table, index }))
}

/// Hand-built BinaryCIF documents for the tests of this module and
/// `bcif_atoms.rs`.
#[cfg(test)]
pub(super) mod testing {
    use rmpv::Value;

    pub fn map(pairs: Vec<(&str, Value)>) -> Value {
        Value::Map(
            pairs
                .into_iter()
                .map(|(k, v)| (Value::from(k), v))
                .collect(),
        )
    }

    /// An encoding step: `kind` and its parameters.
    pub fn step(kind: &str, params: Vec<(&str, Value)>) -> Value {
        let mut pairs = vec![("kind", Value::from(kind))];
        pairs.extend(params);
        map(pairs)
    }

    pub fn typed(code: i64) -> Value {
        step("ByteArray", vec![("type", Value::from(code))])
    }

    /// Encoded data: bytes and the steps that made them.
    pub fn data(bytes: Vec<u8>, encoding: Vec<Value>) -> Value {
        map(vec![
            ("data", Value::Binary(bytes)),
            ("encoding", Value::Array(encoding)),
        ])
    }

    pub fn int32s(values: &[i32]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    pub fn int_data(values: &[i32]) -> Value {
        data(int32s(values), vec![typed(3)])
    }

    pub fn float_data(values: &[f64]) -> Value {
        let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        data(bytes, vec![typed(33)])
    }

    /// A StringArray of `values` ("" for no value: index -1).
    pub fn string_data(values: &[&str]) -> Value {
        let mut table: Vec<&str> = Vec::new();
        let index: Vec<i32> = values
            .iter()
            .map(|v| {
                if v.is_empty() {
                    return -1;
                }
                let at = table.iter().position(|t| t == v).unwrap_or_else(|| {
                    table.push(v);
                    table.len() - 1
                });
                at as i32
            })
            .collect();
        let mut offsets = vec![0];
        for t in &table {
            offsets.push(offsets.last().unwrap() + t.len() as i32);
        }
        let array = step(
            "StringArray",
            vec![
                ("dataEncoding", Value::Array(vec![typed(3)])),
                ("stringData", Value::from(table.concat())),
                ("offsetEncoding", Value::Array(vec![typed(3)])),
                ("offsets", Value::Binary(int32s(&offsets))),
            ],
        );
        data(int32s(&index), vec![array])
    }

    pub fn column(name: &str, data: Value, mask: Option<Value>) -> Value {
        map(vec![
            ("name", Value::from(name)),
            ("data", data),
            ("mask", mask.unwrap_or(Value::Nil)),
        ])
    }

    /// A file with one data block holding `category` with `columns`.
    pub fn file(category: &str, rows: usize, columns: Vec<Value>) -> Vec<u8> {
        let category = map(vec![
            ("name", Value::from(category)),
            ("rowCount", Value::from(rows as u64)),
            ("columns", Value::Array(columns)),
        ]);
        let block = map(vec![
            ("header", Value::from("TEST")),
            ("categories", Value::Array(vec![category])),
        ]);
        pack(&map(vec![
            ("encoder", Value::from("prot2prot tests")),
            ("version", Value::from("0.3.0")),
            ("dataBlocks", Value::Array(vec![block])),
        ]))
    }

    pub fn pack(v: &Value) -> Vec<u8> {
        let mut out = Vec::new();
        rmpv::encode::write_value(&mut out, v).unwrap();
        out
    }
}

#[cfg(test)]
mod tests {
    use rmpv::Value;

    use super::testing::*;
    use super::*;

    fn int_values(a: Array) -> Vec<i64> {
        match a {
            Array::Int(v) => v,
            other => panic!("expected integers, got {}", other.what()),
        }
    }

    fn float_values(a: Array) -> Vec<f64> {
        match a {
            Array::Float(v) => v,
            other => panic!("expected floats, got {}", other.what()),
        }
    }

    fn problem(f: Fail) -> P {
        match f {
            Fail::Bad(p) => p,
            Fail::OverBudget => panic!("over budget, expected a problem"),
        }
    }

    fn budget() -> Budget {
        Budget { left: 1 << 20 }
    }

    /// Decodes one encoded-data value of at most `rows` values.
    fn decoded(encoded: &Value, rows: usize) -> Result<Array<'static>, (String, Fail)> {
        let bytes: &'static [u8] = Box::leak(pack(encoded).into_boxed_slice());
        let doc: &'static ValueRef<'static> =
            Box::leak(Box::new(parse_document(bytes, "t").unwrap()));
        decode(doc, "column t", rows, &mut budget()).map_err(|f| (f.at, f.fail))
    }

    fn decode_problem(encoded: &Value, rows: usize) -> (String, P) {
        match decoded(encoded, rows) {
            Ok(a) => panic!("decoded to {} {}", a.len(), a.what()),
            Err((at, f)) => (at, problem(f)),
        }
    }

    #[test]
    fn detection_needs_a_map_with_a_binary_cif_key() {
        assert!(is_binary_cif(b"\x83\xa7encoder\xa3bio"));
        assert!(is_binary_cif(b"\x83\xaadataBlocks\x90"));
        assert!(is_binary_cif(b"\xde\x00\x03\xa7version\xa50.3.0"));
        assert!(is_binary_cif(b"\x81\xd9\x07version"));
        assert!(!is_binary_cif(b"\x83\xa4name"));
        assert!(!is_binary_cif(b"\x83\xa7encod"));
        assert!(!is_binary_cif(b"data_1ABC\n"));
        assert!(!is_binary_cif(b""));
        assert!(!is_binary_cif(b"\x83"));
    }

    #[test]
    fn byte_array_reads_every_type_little_endian() {
        let cases: [(Type, Vec<u8>, Vec<i64>); 6] = [
            (Type::I8, vec![0xff, 0x01, 0x80], vec![-1, 1, -128]),
            (Type::U8, vec![0xff, 0x01], vec![255, 1]),
            (
                Type::I16,
                vec![0x00, 0x80, 0x01, 0x02],
                vec![-32768, 0x0201],
            ),
            (Type::U16, vec![0xff, 0xff], vec![65535]),
            (
                Type::I32,
                vec![0xfe, 0xff, 0xff, 0xff, 1, 0, 0, 0],
                vec![-2, 1],
            ),
            (Type::U32, vec![0xff; 4], vec![4_294_967_295]),
        ];
        for (ty, bytes, want) in cases {
            assert_eq!(int_values(byte_array(&bytes, ty).unwrap()), want);
        }
        let f32s: Vec<u8> = [1.5f32, -0.1]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        assert_eq!(
            float_values(byte_array(&f32s, Type::F32).unwrap()),
            [1.5, f64::from(-0.1f32)]
        );
        let f64s: Vec<u8> = (-2.25f64).to_le_bytes().to_vec();
        assert_eq!(float_values(byte_array(&f64s, Type::F64).unwrap()), [-2.25]);
        // A length that is not a whole number of values.
        let e = byte_array(&[1, 2, 3], Type::I16).err().unwrap();
        assert!(e.to_string().contains("3 bytes"), "{e}");
        // An unknown type code, named with the step.
        let (at, p) = decode_problem(&data(vec![1], vec![typed(7)]), 1);
        assert_eq!(at, "column t, encoding 1 (ByteArray)");
        assert!(p.to_string().contains("data type 7"), "{p}");
    }

    #[test]
    fn fixed_point_gives_the_values_the_mmcif_text_parses_to() {
        let v = float_values(fixed_point(vec![12345, -500, 7], 1000.0, false).unwrap());
        assert_eq!(v, ["12.345".parse::<f64>().unwrap(), -0.5, 0.007]);
        // Single-precision sources are rounded to single precision.
        let v = float_values(fixed_point(vec![12345], 1000.0, true).unwrap());
        assert_eq!(v, [f64::from(12.345f32)]);
        assert!(fixed_point(vec![1], 0.0, false).is_err());
        assert!(fixed_point(vec![1], f64::NAN, false).is_err());
        // Through a document: srcType 32, factor written as an integer.
        let enc = data(
            int32s(&[1500]),
            vec![
                step(
                    "FixedPoint",
                    vec![("factor", Value::from(100)), ("srcType", Value::from(32))],
                ),
                typed(3),
            ],
        );
        assert_eq!(float_values(decoded(&enc, 1).ok().unwrap()), [15.0]);
        let wrong = data(
            int32s(&[1]),
            vec![
                step("FixedPoint", vec![("factor", Value::from("x"))]),
                typed(3),
            ],
        );
        let (at, p) = decode_problem(&wrong, 1);
        assert_eq!(at, "column t, encoding 1 (FixedPoint)");
        assert_eq!(
            p,
            P::WrongType {
                field: "factor".into(),
                expected: "a number",
                found: "the string \"x\"".into()
            }
        );
    }

    #[test]
    fn interval_quantization_spreads_steps_between_min_and_max() {
        let v = float_values(interval_quantization(vec![0, 2, 4], 1.0, 2.0, 5, false).unwrap());
        assert_eq!(v, [1.0, 1.5, 2.0]);
        assert!(interval_quantization(vec![0], 1.0, 2.0, 1, false).is_err());
        assert!(interval_quantization(vec![0], f64::INFINITY, 2.0, 3, false).is_err());
    }

    #[test]
    fn run_length_expands_pairs_within_the_declared_size_and_budget() {
        let v = int_values(
            run_length(vec![7, 3, -1, 2], 5, 5, &mut budget())
                .ok()
                .unwrap(),
        );
        assert_eq!(v, [7, 7, 7, -1, -1]);
        let err = |v: Vec<i64>, size, max| {
            problem(run_length(v, size, max, &mut budget()).err().unwrap())
        };
        assert_eq!(
            err(vec![7, 3], 4, 10),
            P::Length {
                expected: 4,
                found: 3
            }
        );
        assert!(err(vec![7, 3, 1], 3, 10).to_string().contains("pairs"));
        assert!(err(vec![7, -3], 0, 10).to_string().contains("negative"));
        assert!(
            err(vec![7, 30], 30, 10)
                .to_string()
                .contains("more than the 10")
        );
        // A huge declared and consistent size is refused before allocation.
        let mut small = Budget { left: 800 };
        assert!(matches!(
            run_length(vec![1, 101], 101, usize::MAX, &mut small),
            Err(Fail::OverBudget)
        ));
        assert!(run_length(vec![1, 100], 100, usize::MAX, &mut small).is_ok());
    }

    #[test]
    fn delta_accumulates_from_the_origin() {
        assert_eq!(
            int_values(delta(vec![5, 1, -2], 100).unwrap()),
            [105, 106, 104]
        );
        assert_eq!(int_values(delta(vec![], 3).unwrap()), Vec::<i64>::new());
        assert!(delta(vec![i64::MAX, 1], 0).is_err());
    }

    #[test]
    fn integer_packing_joins_pieces_at_the_limit() {
        let unpack = |v: Vec<i64>, bytes, unsigned, size| integer_packing(v, bytes, unsigned, size);
        let ok = |v, bytes, unsigned, size| int_values(unpack(v, bytes, unsigned, size).unwrap());
        assert_eq!(ok(vec![255, 255, 10, 3], 1, true, 2), [520, 3]);
        assert_eq!(
            ok(vec![127, 1, -128, -128, -4, 0], 1, false, 3),
            [128, -260, 0]
        );
        assert_eq!(ok(vec![65535, 1, 7], 2, true, 2), [65536, 7]);
        assert_eq!(ok(vec![-32768, -1, 32767, 0], 2, false, 2), [-32769, 32767]);
        // Data already of the declared size was not packed (as molstar).
        assert_eq!(ok(vec![255, 3], 1, true, 2), [255, 3]);
        assert!(
            unpack(vec![255, i64::MAX], 1, true, 1)
                .unwrap_err()
                .to_string()
                .contains("overflows")
        );
        let e = unpack(vec![255, 255], 1, true, 1).unwrap_err();
        assert!(e.to_string().contains("ends inside"), "{e}");
        assert_eq!(
            unpack(vec![1, 2, 3], 1, true, 2).unwrap_err(),
            P::Length {
                expected: 2,
                found: 3
            }
        );
        assert!(
            unpack(vec![1, 2], 3, true, 1)
                .unwrap_err()
                .to_string()
                .contains("byteCount 3")
        );
    }

    /// Rows of a decoded string column (with its mask) as text.
    fn texts(encoded: &Value, mask: Option<&Value>, rows: usize) -> Vec<Option<String>> {
        let values = decoded(encoded, rows).ok().unwrap();
        let mask = mask.map(|m| int_values(decoded(m, rows).ok().unwrap()));
        let col = Column {
            name: "t".into(),
            values,
            mask,
        };
        (0..rows)
            .map(|r| col.text(r).map(|t| t.into_owned()))
            .collect()
    }

    #[test]
    fn string_array_cuts_the_string_data_at_decoded_offsets() {
        let col = string_data(&["CA", "", "N", "CA", "O5'"]);
        let t = texts(&col, None, 5);
        let want = [Some("CA"), None, Some("N"), Some("CA"), Some("O5'")];
        assert_eq!(t, want.map(|s| s.map(String::from)));
        // The mask hides values: 1 is `.`, 2 is `?`.
        let mask = data(vec![0, 1, 0, 2, 0], vec![typed(4)]);
        let t = texts(&col, Some(&mask), 5);
        assert_eq!(
            t,
            [Some("CA"), None, Some("N"), None, Some("O5'")].map(|s| s.map(String::from))
        );
        // Numbers read as text as pdbtbx reads numeric values as text.
        assert_eq!(texts(&int_data(&[-7]), None, 1), [Some("-7".to_string())]);
        assert_eq!(
            texts(&float_data(&[1.0, 2.5]), None, 2),
            [Some("1".into()), Some("2.5".into())]
        );
    }

    /// A StringArray step over `stringData` with Int32 `offsets` and
    /// Int32 `indices`.
    fn string_step(text: &str, offsets: &[i32], indices: &[i32]) -> Value {
        let array = step(
            "StringArray",
            vec![
                ("dataEncoding", Value::Array(vec![typed(3)])),
                ("stringData", Value::from(text)),
                ("offsetEncoding", Value::Array(vec![typed(3)])),
                ("offsets", Value::Binary(int32s(offsets))),
            ],
        );
        data(int32s(indices), vec![array])
    }

    #[test]
    fn string_array_checks_offsets_and_indices() {
        let (at, p) = decode_problem(&string_step("AB", &[0, 1, 5], &[0]), 1);
        assert_eq!(at, "column t, encoding 1 (StringArray) offsets");
        assert!(p.to_string().contains("1..5"), "{p}");
        // Not on a character boundary of "é" (2 bytes).
        let (_, p) = decode_problem(&string_step("é", &[0, 1], &[0]), 1);
        assert!(p.to_string().contains("character boundaries"), "{p}");
        let (at, p) = decode_problem(&string_step("AB", &[0, 1, 2], &[2]), 1);
        assert_eq!(at, "column t, encoding 1 (StringArray) indices");
        assert!(
            p.to_string().contains("index 2 is outside the 2 strings"),
            "{p}"
        );
        // StringArray applies to raw bytes, not to decoded integers.
        let mut retyped = string_step("AB", &[0, 1, 2], &[0]);
        if let Value::Map(m) = &mut retyped
            && let Value::Array(steps) = &mut m[1].1
        {
            steps.push(typed(3));
        }
        let (_, p) = decode_problem(&retyped, 1);
        assert!(p.to_string().contains("raw bytes"), "{p}");
    }

    #[test]
    fn an_unknown_or_missing_step_is_named() {
        let enc = data(int32s(&[1]), vec![step("Zstd", vec![]), typed(3)]);
        let (at, p) = decode_problem(&enc, 1);
        assert_eq!(at, "column t, encoding 1 (Zstd)");
        assert_eq!(p, P::UnknownEncoding("Zstd".into()));
        assert!(
            p.to_string().contains("expected ByteArray, FixedPoint"),
            "{p}"
        );
        let (_, p) = decode_problem(&data(vec![1], vec![]), 1);
        assert!(p.to_string().contains("no ByteArray"), "{p}");
        let (at, p) = decode_problem(&data(vec![1], vec![map(vec![])]), 1);
        assert_eq!(at, "column t, encoding 1 of 1");
        assert_eq!(p, P::Missing("`kind`".into()));
        // FixedPoint on floats is a type error, not a panic.
        let enc = data(
            vec![0; 8],
            vec![
                step("FixedPoint", vec![("factor", Value::from(10))]),
                typed(33),
            ],
        );
        assert!(
            decode_problem(&enc, 1)
                .1
                .to_string()
                .contains("applies to integers")
        );
    }

    #[test]
    fn numbers_and_integers_read_from_any_column_type() {
        let col = |v: Value, rows| Column {
            name: "t".into(),
            values: decoded(&v, rows).ok().unwrap(),
            mask: None,
        };
        let s = col(string_data(&["12.5", "x", "", "3"]), 4);
        assert_eq!(s.number(0), Ok(Some(12.5)));
        assert!(s.number(1).unwrap_err().to_string().contains("row 2"));
        assert_eq!(s.number(2), Ok(None));
        assert_eq!(s.integer(3), Ok(Some(3)));
        assert!(
            s.integer(0)
                .unwrap_err()
                .to_string()
                .contains("not an integer")
        );
        let f = col(float_data(&[4.0, 4.5]), 2);
        assert_eq!(f.integer(0), Ok(Some(4)));
        assert!(f.integer(1).is_err());
        assert_eq!(col(int_data(&[9]), 1).number(0), Ok(Some(9.0)));
    }

    #[test]
    fn a_document_of_countless_tiny_values_is_refused_before_parsing() {
        // An array declaring and holding more values than the cap.
        let n = MAX_VALUES as u32 + 1;
        let mut data = vec![0xdd];
        data.extend(n.to_be_bytes());
        data.resize(data.len() + n as usize, 0xc0);
        let e = parse_document(&data, "t").unwrap_err().to_string();
        assert!(e.contains("more than 1000000 MessagePack values"), "{e}");
        // Declared but absent values are left to the parser (truncation).
        let e = parse_document(&data[..100], "t").unwrap_err().to_string();
        assert!(e.contains("more than"), "{e}");
        // Exactly at the cap, in values of every size class: the scanner
        // must step over each payload to count right.
        let units: [&[u8]; 6] = [
            b"\xa2ab",
            b"\xc4\x02\x01\x02",
            b"\xcb\x3f\xf8\0\0\0\0\0\0",
            b"\xd4\x01\x07",
            b"\xcd\x01\x00",
            b"\x81\xc0\xc0",
        ];
        let at_cap = |extra: usize| {
            // The map unit is 3 values, the rest 1.
            let mut body = Vec::new();
            let (mut values, mut items) = (1usize, 0u32);
            while values + 3 <= MAX_VALUES + extra {
                let u = units[items as usize % units.len()];
                values += if u[0] == 0x81 { 3 } else { 1 };
                body.extend_from_slice(u);
                items += 1;
            }
            while values < MAX_VALUES + extra {
                body.push(0xc0);
                values += 1;
                items += 1;
            }
            let mut doc = vec![0xdd];
            doc.extend(items.to_be_bytes());
            doc.extend(body);
            doc
        };
        assert!(within_value_cap(&at_cap(0)));
        assert!(parse_document(&at_cap(0), "t").is_ok());
        assert!(!within_value_cap(&at_cap(1)));
        // Real files are far below the cap.
        assert!(within_value_cap(&file("atom_site", 1, vec![])));
    }

    #[test]
    fn the_document_must_be_one_complete_value() {
        let bytes = file("atom_site", 1, vec![]);
        assert!(parse_document(&bytes, "t").is_ok());
        let mut longer = bytes.clone();
        longer.push(0xc0);
        let e = parse_document(&longer, "t.bcif").unwrap_err().to_string();
        assert!(
            e.contains("t.bcif: BinaryCIF document") && e.contains("1 bytes after"),
            "{e}"
        );
        for cut in 0..bytes.len() {
            let e = parse_document(&bytes[..cut], "t").unwrap_err();
            assert!(
                matches!(
                    e,
                    StructureError::BinaryCif {
                        problem: P::MessagePack(_),
                        ..
                    }
                ),
                "{e}"
            );
        }
    }
}
