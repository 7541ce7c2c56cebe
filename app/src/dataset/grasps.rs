//! A grasp dataset ([`Dataset`]), its labels and read options, and the file formats by path
//! ([`load`], [`save`]).

use std::path::{Path, PathBuf};

use super::{csv, numpy, problem, validate, DatasetError, Place};

use synergy_hands::{Hand, HandSpec};

/// The labels of one grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Label {
    /// Object id, 1..=20 (thesis Table A.1).
    pub object: u8,
    /// Grasp-type id, 1..=8 (thesis Table A.2).
    pub grasp: u8,
}

/// Object pose in the palm frame at the time of the grasp: position (metres) and orientation
/// as a unit quaternion (w, x, y, z), MuJoCo's convention.
pub type ObjectPose = [f64; 7];

/// The names of the optional pose columns, in order.
pub const POSE_COLUMNS: [&str; 7] = [
    "obj_px", "obj_py", "obj_pz", "obj_qw", "obj_qx", "obj_qy", "obj_qz",
];

/// How to read a dataset.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadOptions {
    /// The hand the file must be for; `None` infers it (CSV: from the header, NumPy: from D).
    pub hand: Option<Hand>,
    /// How far (degrees) an angle may lie outside its joint's range and still be accepted.
    pub range_tolerance_deg: f64,
    /// At most this many problems are listed; the rest are counted.
    pub max_problems: usize,
}

impl Default for LoadOptions {
    /// `hand = None`, `range_tolerance_deg = 0.5`, `max_problems = 100`.
    fn default() -> Self {
        Self {
            hand: None,
            range_tolerance_deg: 0.5,
            max_problems: 100,
        }
    }
}

/// A valid grasp dataset of one hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    pub(super) hand: Hand,
    /// N × D, row-major, degrees.
    pub(super) angles: Vec<f64>,
    pub(super) labels: Vec<Label>,
    pub(super) poses: Option<Vec<ObjectPose>>,
}

impl Dataset {
    /// Build a dataset from values in memory, with the same checks as a file gets (problems are
    /// placed as `<memory>[row, column]`).
    pub fn new(
        hand: Hand,
        angles: Vec<f64>,
        labels: Vec<Label>,
        poses: Option<Vec<ObjectPose>>,
        options: &LoadOptions,
    ) -> Result<Self, DatasetError> {
        let memory = Path::new("<memory>");
        let d = hand.spec().dof();
        if angles.len() != labels.len() * d
            || poses.as_ref().is_some_and(|p| p.len() != labels.len())
        {
            return Err(problem::single(
                memory,
                Place::File,
                format!(
                    "{} labels need {} angles ({} per grasp) and as many poses; got {} angles",
                    labels.len(),
                    labels.len() * d,
                    d,
                    angles.len()
                ),
            ));
        }
        let raw = validate::RawRows {
            hand,
            origins: (0..labels.len()).collect(),
            angles,
            labels: labels
                .iter()
                .map(|l| (i64::from(l.object), i64::from(l.grasp)))
                .collect(),
            poses,
            unparsed: Default::default(),
        };
        let mut problems = problem::Problems::new(options.max_problems);
        let dataset = validate::validate(
            raw,
            &validate::ArrayLocator::memory(hand),
            options,
            &mut problems,
        );
        problems.into_result(())?;
        dataset.ok_or_else(|| problem::single(memory, Place::File, "no grasps"))
    }

    /// Which hand.
    pub fn hand(&self) -> Hand {
        self.hand
    }

    /// The hand's specification.
    pub fn spec(&self) -> &'static HandSpec {
        self.hand.spec()
    }

    /// Number of grasps (N).
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Never true for a loaded dataset (empty files are refused); here for completeness.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Number of joints per grasp (D).
    pub fn dof(&self) -> usize {
        self.spec().dof()
    }

    /// Joint angles of grasp `i`, degrees, in column order.
    pub fn grasp(&self, i: usize) -> &[f64] {
        let d = self.dof();
        &self.angles[i * d..(i + 1) * d]
    }

    /// All joint angles, N × D row-major, degrees.
    pub fn angles(&self) -> &[f64] {
        &self.angles
    }

    /// Labels, one per grasp.
    pub fn labels(&self) -> &[Label] {
        &self.labels
    }

    /// Object poses in the palm frame, when the file had them.
    pub fn poses(&self) -> Option<&[ObjectPose]> {
        self.poses.as_deref()
    }

    /// SHA-256 (hex) of the dataset's canonical CSV text: the same for a CSV file and the NumPy
    /// pair converted from it.
    pub fn content_hash(&self) -> String {
        use sha2::Digest as _;
        let digest = sha2::Sha256::digest(csv::to_string(self).as_bytes());
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Object ids present, ascending, each with the indices of its grasps.
    pub fn grasps_by_object(&self) -> std::collections::BTreeMap<u8, Vec<usize>> {
        let mut map = std::collections::BTreeMap::<u8, Vec<usize>>::new();
        for (i, l) in self.labels.iter().enumerate() {
            map.entry(l.object).or_default().push(i);
        }
        map
    }
}

/// The two on-disk formats.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Format {
    /// One CSV file with a header.
    Csv(PathBuf),
    /// A folder with `grasps.npy`, `labels.npy` and optionally `poses.npy`.
    NumpyPair(PathBuf),
}

impl Format {
    /// The format a path names: `*.csv` is CSV; a folder, or a path to a `grasps.npy` or
    /// `labels.npy` file, is a NumPy pair (the folder holding them); anything else is refused.
    pub fn of_path(path: &Path) -> Result<Self, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("csv") => Ok(Format::Csv(path.to_path_buf())),
            Some("npy") => {
                let dir = path.parent().unwrap_or(Path::new("."));
                let dir = if dir.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    dir
                };
                Ok(Format::NumpyPair(dir.to_path_buf()))
            }
            None => Ok(Format::NumpyPair(path.to_path_buf())),
            Some(other) => Err(format!(
                "{}: unknown dataset format '.{other}': expected a .csv file, or a folder (or \
                 .npy file) of the NumPy pair grasps.npy + labels.npy",
                path.display()
            )),
        }
    }
}

/// The bundled datasets' folder: `data/` in the source tree, or in an install's home.
pub fn data_dir() -> std::path::PathBuf {
    synergy_hands::home::home().data()
}

/// The bundled dataset of a hand, `data/<hand>.csv` in the source tree.
pub fn bundled(hand: Hand) -> std::path::PathBuf {
    data_dir().join(format!("{}.csv", hand.id()))
}

/// The largest dataset file read (1 GiB; 200 000 Shadow grasps as CSV are ~60 MB).
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// The bytes of a dataset file: only a regular file (a named pipe would block forever and a
/// device like /dev/zero never ends, also behind a symlink), and at most [`MAX_FILE_BYTES`].
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>, DatasetError> {
    use std::io::Read as _;
    let fail = |msg: String| problem::single(path, Place::File, msg);
    let meta = std::fs::metadata(path).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    if !meta.is_file() {
        let what = {
            use std::os::unix::fs::FileTypeExt as _;
            let t = meta.file_type();
            if t.is_dir() {
                "a folder"
            } else if t.is_fifo() {
                "a named pipe"
            } else if t.is_char_device() || t.is_block_device() {
                "a device"
            } else if t.is_socket() {
                "a socket"
            } else {
                "not a file"
            }
        };
        return Err(fail(format!(
            "this is {what}, not a regular file: datasets are read from regular files"
        )));
    }
    let too_big = |size: u64| {
        fail(format!(
            "the file is {:.2} GiB, more than the {} GiB a dataset may be",
            size as f64 / (1u64 << 30) as f64,
            MAX_FILE_BYTES >> 30
        ))
    };
    if meta.len() > MAX_FILE_BYTES {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| fail(format!("cannot read the file: {e}")))?;
    // A file that grew while being read.
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// Read a dataset from a CSV file or a NumPy pair, by [`Format::of_path`].
pub fn load(path: &Path, options: &LoadOptions) -> Result<Dataset, DatasetError> {
    match Format::of_path(path) {
        Ok(Format::Csv(p)) => csv::read(&p, options),
        Ok(Format::NumpyPair(dir)) => numpy::read(&dir, options),
        Err(msg) => Err(problem::single(path, Place::File, msg)),
    }
}

/// Write a dataset as CSV or a NumPy pair, by [`Format::of_path`]. Files are written to
/// temporary names first and renamed into place, so a failed write leaves no partial file.
pub fn save(dataset: &Dataset, path: &Path) -> std::io::Result<()> {
    match Format::of_path(path) {
        Ok(Format::Csv(p)) => csv::write(dataset, &p),
        Ok(Format::NumpyPair(dir)) => numpy::write(dataset, &dir),
        Err(msg) => Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, msg)),
    }
}

/// Write `bytes` to `path` through a temporary file in the same folder and a rename.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    let (tmp, mut file) = create_temp(path)?;
    let result = file
        .write_all(bytes)
        .and_then(|()| file.flush())
        .and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A new temporary sibling of `path` to write it through, created exclusively (`O_EXCL`,
/// `O_NOFOLLOW`) under a name no one can guess beforehand: a link planted in a shared folder
/// is never followed, and a name taken is skipped for another.
pub(crate) fn create_temp(path: &Path) -> std::io::Result<(PathBuf, std::fs::File)> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut last = None;
    for _ in 0..16 {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        // The address of a stack value varies with ASLR; mixed in, the name is not
        // predictable from the pid and the clock alone.
        let salt = &n as *const u64 as u64;
        let tag = (u64::from(nanos) ^ salt.rotate_left(17) ^ n.wrapping_mul(0x9e37_79b9_7f4a_7c15))
            & 0xffff_ffff_ffff;
        let tmp = path.with_file_name(format!(".{name}.tmp{}-{tag:012x}", std::process::id()));
        match open_new(&tmp) {
            Ok(file) => return Ok((tmp, file)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no temporary name was free")))
}

/// Create `path` as a new file: fails (`AlreadyExists`) on anything already there, a link
/// included, which is never followed.
fn open_new(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt as _;
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
        .open(path)
}

#[cfg(test)]
mod temp_tests {
    use super::*;

    /// A link planted where a temporary file is created is never written through: the
    /// creation fails and the link's target is untouched; a free name is created.
    #[test]
    fn a_planted_link_is_never_followed() {
        let dir = tempfile::tempdir().expect("tempdir");
        let victim = dir.path().join("victim");
        std::fs::write(&victim, "precious").expect("write");
        let planted = dir.path().join(".out.csv.tmp1");
        std::os::unix::fs::symlink(&victim, &planted).expect("symlink");
        let e = open_new(&planted).expect_err("a link is not opened");
        assert_eq!(e.kind(), std::io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read_to_string(&victim).expect("read"), "precious");
        // Negative control: a free name is created, and each temporary name is new.
        let (a, _) = create_temp(&dir.path().join("out.csv")).expect("created");
        let (b, _) = create_temp(&dir.path().join("out.csv")).expect("created");
        assert_ne!(a, b);
        // Writing the file goes through one and leaves none behind.
        write_atomically(&dir.path().join("x.csv"), b"data").expect("written");
        assert_eq!(
            std::fs::read_to_string(dir.path().join("x.csv")).expect("read"),
            "data"
        );
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(".x.csv"))
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }
}
