//! Off-screen frames: MuJoCo's renderer on an OSMesa (CPU, llvmpipe) OpenGL context, so frames
//! render with no display and no GPU, over SSH. Frames are RGB, top row first, and can be
//! written as PNG.
//!
//! The recipe: `OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, NULL)` and
//! `OSMesaMakeCurrent` on a CPU buffer, then MuJoCo's context in offscreen mode; rows come back
//! bottom-up and are flipped; the MuJoCo context is dropped while the GL context is current.

use std::ffi::c_void;
use std::path::Path;

use mujoco_rs::prelude::MjModel;
use mujoco_rs::wrappers::mj_rendering::{MjrContext, MjrRectangle};
use mujoco_rs::wrappers::mj_visualization::{MjvCamera, MjvOption, MjvPerturb, MjvScene};

use crate::mjcf::MAX_FRAME;
use crate::sim::Simulation;

const OSMESA_RGBA: u32 = 0x1908;
const GL_UNSIGNED_BYTE: u32 = 0x1401;

type CreateContextExt = unsafe extern "C" fn(u32, i32, i32, i32, *mut c_void) -> *mut c_void;
type MakeCurrent = unsafe extern "C" fn(*mut c_void, *mut c_void, u32, i32, i32) -> u8;
type DestroyContext = unsafe extern "C" fn(*mut c_void);

/// OSMesa's entry points, loaded when the first renderer is made rather than linked: linking
/// the library loads LLVM (llvmpipe) and runs its initialisers before `main` in every start
/// of the program — about 35 ms of the 38 ms a `synergy --version` took, paid by every
/// command and every plugin worker though only rendering needs it. Loaded with RTLD_GLOBAL so
/// that MuJoCo finds the GL functions of the current context as it did when linked.
struct OsMesa {
    create: CreateContextExt,
    make_current: MakeCurrent,
    destroy: DestroyContext,
}

/// The library's file names, the runtime's first (Debian's libosmesa6), the -dev symlink next.
const OSMESA_LIBRARIES: [&std::ffi::CStr; 2] = [c"libOSMesa.so.8", c"libOSMesa.so"];

fn osmesa() -> Result<&'static OsMesa, RenderError> {
    static LIBRARY: std::sync::OnceLock<Result<OsMesa, String>> = std::sync::OnceLock::new();
    LIBRARY
        .get_or_init(|| {
            let mut why = String::new();
            for name in OSMESA_LIBRARIES {
                // SAFETY: a NUL-terminated name; the handle is never closed (the functions
                // stay valid for the whole process).
                let handle = unsafe { libc::dlopen(name.as_ptr(), libc::RTLD_NOW | libc::RTLD_GLOBAL) };
                if handle.is_null() {
                    // SAFETY: dlerror returns NULL or a NUL-terminated message.
                    let e = unsafe { libc::dlerror() };
                    if why.is_empty() && !e.is_null() {
                        why = unsafe { std::ffi::CStr::from_ptr(e) }.to_string_lossy().into_owned();
                    }
                    continue;
                }
                let symbol = |n: &std::ffi::CStr| {
                    // SAFETY: a valid handle and a NUL-terminated name.
                    let p = unsafe { libc::dlsym(handle, n.as_ptr()) };
                    (!p.is_null())
                        .then_some(p)
                        .ok_or_else(|| format!("{} has no {}", name.to_string_lossy(), n.to_string_lossy()))
                };
                let (c, m, d) = (
                    symbol(c"OSMesaCreateContextExt")?,
                    symbol(c"OSMesaMakeCurrent")?,
                    symbol(c"OSMesaDestroyContext")?,
                );
                // SAFETY: the symbols are OSMesa's functions of these C signatures (GL/osmesa.h).
                return Ok(unsafe {
                    OsMesa {
                        create: std::mem::transmute::<*mut c_void, CreateContextExt>(c),
                        make_current: std::mem::transmute::<*mut c_void, MakeCurrent>(m),
                        destroy: std::mem::transmute::<*mut c_void, DestroyContext>(d),
                    }
                });
            }
            Err(format!(
                "cannot load OSMesa ({why}): rendering needs Debian's libosmesa6, which scripts/setup installs"
            ))
        })
        .as_ref()
        .map_err(|e| RenderError::Context(e.clone()))
}

/// Why a frame could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// OSMesa refused to create or bind a context.
    #[error("OSMesa: {0}")]
    Context(String),
    /// A frame size the scene does not allow.
    #[error("frame size {0}×{1} is outside 16×16..={2}×{3}")]
    Size(u32, u32, u32, u32),
    /// No camera of that name.
    #[error("no camera '{0}' in the scene: expected one of {1}")]
    Camera(String, String),
    /// MuJoCo could not read the frame back.
    #[error("reading the frame: {0}")]
    Read(String),
    /// The PNG could not be written.
    #[error("writing {path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The caller asked the render to stop (after `0` of `1` frames).
    #[error("stopped after {0} of {1} frames")]
    Stopped(usize, usize),
}

/// An RGB frame, top row first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height × 3` bytes.
    pub rgb: Vec<u8>,
}

impl Frame {
    /// The frame `shrink` times smaller on each side (nearest pixel: every `shrink`-th pixel
    /// of every `shrink`-th row), exactly as [`contact_sheet`] samples its tiles.
    pub fn shrunk(&self, shrink: u32) -> Frame {
        let s = shrink.max(1) as usize;
        let (w, h) = (self.width as usize / s, self.height as usize / s);
        let mut rgb = Vec::with_capacity(w * h * 3);
        for y in 0..h {
            for x in 0..w {
                let src = ((y * s) * self.width as usize + x * s) * 3;
                rgb.extend_from_slice(&self.rgb[src..src + 3]);
            }
        }
        Frame {
            width: w as u32,
            height: h as u32,
            rgb,
        }
    }

    /// Write as PNG (through a temporary file and a rename).
    pub fn save_png(&self, path: &Path) -> Result<(), RenderError> {
        let fail = |message: String| RenderError::Write {
            path: path.display().to_string(),
            message,
        };
        let tmp = path.with_extension("png.tmp");
        image::save_buffer_with_format(
            &tmp,
            &self.rgb,
            self.width,
            self.height,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| fail(e.to_string()))?;
        std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            fail(e.to_string())
        })
    }
}

/// Write frames as PNG files (`files[k]` for `frames[k]`), encoding on every core: PNG
/// compression costs about as much as rendering a frame, and frames are independent. Calls
/// `on_saved(k)` on this thread as each file is written (in completion order); the first
/// failure is returned once all workers stop.
pub fn save_pngs(
    frames: &[Frame],
    files: &[std::path::PathBuf],
    on_saved: &mut dyn FnMut(usize),
) -> Result<(), RenderError> {
    assert_eq!(frames.len(), files.len(), "one file per frame");
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(frames.len().max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            let tx = tx.clone();
            let next = &next;
            scope.spawn(move || loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if k >= frames.len() {
                    break;
                }
                let result = frames[k].save_png(&files[k]);
                let failed = result.is_err();
                if tx.send((k, result)).is_err() || failed {
                    break;
                }
            });
        }
        drop(tx);
        let mut first_error = None;
        for (k, result) in rx {
            match result {
                Ok(()) => on_saved(k),
                Err(e) => {
                    // Stop handing out frames; keep the first failure.
                    next.store(frames.len(), std::sync::atomic::Ordering::Relaxed);
                    first_error.get_or_insert(e);
                }
            }
        }
        first_error.map_or(Ok(()), Err)
    })
}

/// Tile frames (all of one size) into one contact sheet, `columns` wide, each frame shrunk by
/// `shrink` (nearest pixel), with a 4-pixel white gutter.
pub fn contact_sheet(frames: &[Frame], columns: usize, shrink: u32) -> Option<Frame> {
    let first = frames.first()?;
    let (fw, fh) = (
        (first.width / shrink.max(1)) as usize,
        (first.height / shrink.max(1)) as usize,
    );
    let cols = columns.clamp(1, frames.len());
    let rows = frames.len().div_ceil(cols);
    let gap = 4;
    let (w, h) = (cols * (fw + gap) + gap, rows * (fh + gap) + gap);
    let mut rgb = vec![255u8; w * h * 3];
    for (k, f) in frames.iter().enumerate() {
        let (ox, oy) = (gap + (k % cols) * (fw + gap), gap + (k / cols) * (fh + gap));
        let tile = if shrink > 1 {
            std::borrow::Cow::Owned(f.shrunk(shrink))
        } else {
            std::borrow::Cow::Borrowed(f)
        };
        for y in 0..fh {
            let (src, dst) = (y * fw * 3, ((oy + y) * w + ox) * 3);
            rgb[dst..dst + fw * 3].copy_from_slice(&tile.rgb[src..src + fw * 3]);
        }
    }
    Some(Frame {
        width: w as u32,
        height: h as u32,
        rgb,
    })
}

/// An off-screen renderer for one model and frame size. Not `Send`: the GL context belongs to
/// the thread that made it.
pub struct Renderer {
    ctx: *mut c_void,
    // Boxed so its address stays fixed for OSMesa while the renderer moves.
    _buffer: Box<[u8]>,
    context: Option<MjrContext>,
    scene: MjvScene,
    width: u32,
    height: u32,
    /// The model's camera names, by id.
    cameras: Vec<String>,
    camera: usize,
}

impl Renderer {
    /// A renderer for the simulation's model at `width × height`.
    pub fn new(sim: &Simulation, width: u32, height: u32) -> Result<Self, RenderError> {
        Self::for_model(sim.model(), width, height)
    }

    pub(crate) fn for_model(model: &MjModel, width: u32, height: u32) -> Result<Self, RenderError> {
        if !(16..=MAX_FRAME.0).contains(&width) || !(16..=MAX_FRAME.1).contains(&height) {
            return Err(RenderError::Size(width, height, MAX_FRAME.0, MAX_FRAME.1));
        }
        // SAFETY: plain C calls; the buffer outlives the context (dropped after it in Drop),
        // and MuJoCo's context is made while this GL context is current on this thread.
        let gl = osmesa()?;
        unsafe {
            let ctx = (gl.create)(OSMESA_RGBA, 24, 8, 0, std::ptr::null_mut());
            if ctx.is_null() {
                return Err(RenderError::Context("OSMesaCreateContextExt failed".into()));
            }
            let mut buffer = vec![0u8; width as usize * height as usize * 4].into_boxed_slice();
            if (gl.make_current)(
                ctx,
                buffer.as_mut_ptr().cast(),
                GL_UNSIGNED_BYTE,
                width as i32,
                height as i32,
            ) == 0
            {
                (gl.destroy)(ctx);
                return Err(RenderError::Context("OSMesaMakeCurrent failed".into()));
            }
            let mut context = MjrContext::new(model);
            context.offscreen();
            let cameras = (0..model.ffi().ncam as usize)
                .map(|id| {
                    let adr = model.name_camadr()[id] as usize;
                    model.names()[adr..]
                        .iter()
                        .take_while(|c| **c != 0)
                        .map(|c| *c as u8 as char)
                        .collect()
                })
                .collect();
            Ok(Self {
                ctx,
                _buffer: buffer,
                context: Some(context),
                scene: MjvScene::new(model, 2000),
                width,
                height,
                cameras,
                camera: 0,
            })
        }
    }

    /// Render from the camera with this name (the scenes have `front` and `side`).
    pub fn set_camera(&mut self, name: &str) -> Result<(), RenderError> {
        self.camera = self
            .cameras
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| RenderError::Camera(name.to_string(), self.cameras.join(", ")))?;
        Ok(())
    }

    /// Render the simulation's current state from the chosen camera (`front` unless set).
    pub fn render(&mut self, sim: &mut Simulation) -> Result<Frame, RenderError> {
        self.render_data(sim.data_mut())
    }

    /// Render a state of the model this renderer was made for.
    pub(crate) fn render_data(
        &mut self,
        data: &mut mujoco_rs::prelude::MjData<std::sync::Arc<MjModel>>,
    ) -> Result<Frame, RenderError> {
        let mut camera = MjvCamera::new_fixed(self.camera);
        // Sites are markers of a model's tasks and sensors (robosuite's grip sites, OpenAI's
        // targets), never part of the hand or the object: none is drawn.
        let option = MjvOption {
            sitegroup: [0; 6],
            ..Default::default()
        };
        self.scene
            .update(data, &option, &MjvPerturb::default(), &mut camera);
        let viewport = MjrRectangle {
            left: 0,
            bottom: 0,
            width: self.width as i32,
            height: self.height as i32,
        };
        let context = self
            .context
            .as_ref()
            .ok_or_else(|| RenderError::Read("no context".into()))?;
        self.scene.render(&viewport, context);
        let (w, h) = (self.width as usize, self.height as usize);
        let mut rgb = vec![0u8; w * h * 3];
        context
            .read_pixels(Some(&mut rgb), None, &viewport)
            .map_err(|e| RenderError::Read(format!("MuJoCo: {e}")))?;
        // OpenGL rows are bottom-up.
        let mut flipped = vec![0u8; rgb.len()];
        for (row, chunk) in rgb.chunks_exact(w * 3).enumerate() {
            flipped[(h - 1 - row) * w * 3..(h - row) * w * 3].copy_from_slice(chunk);
        }
        Ok(Frame {
            width: self.width,
            height: self.height,
            rgb: flipped,
        })
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // MuJoCo's context must go while the GL context is still current.
        self.context = None;
        // SAFETY: the context was created by OSMesaCreateContextExt (so the library is
        // loaded) and is destroyed once.
        if let Ok(gl) = osmesa() {
            unsafe { (gl.destroy)(self.ctx) };
        }
    }
}

/// Whether a rendered pixel shows a hand: both hands are white or light grey (the Shadow
/// model's own material, and ours for the iCub), lit: bright and without hue. Nothing else in
/// the scenes is: the floor is sand, the sky green or black, objects coloured (a blue box is
/// blue, so a hand must not be). Tests use it to check that a frame shows the hand.
pub fn is_hand_colour([r, g, b]: [u8; 3]) -> bool {
    let (r, g, b) = (i32::from(r), i32::from(g), i32::from(b));
    r.min(g).min(b) >= 150 && r.max(g).max(b) - r.min(g).min(b) <= 16
}

impl Frame {
    /// How many pixels show the hand ([`is_hand_colour`]).
    pub fn hand_pixels(&self) -> usize {
        self.rgb
            .chunks_exact(3)
            .filter(|p| is_hand_colour([p[0], p[1], p[2]]))
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mjcf::Quality;
    use crate::spec::Hand;

    /// A sheet tiled from frames shrunk beforehand (what a streamed render keeps) is the sheet
    /// tiled from the whole frames, pixel for pixel; an odd size drops its last column and row.
    #[test]
    fn a_sheet_of_shrunk_frames_is_the_sheet_of_the_frames() {
        let frame = |seed: u8| Frame {
            width: 7,
            height: 5,
            rgb: (0..7 * 5 * 3)
                .map(|i| (i as u8).wrapping_mul(seed))
                .collect(),
        };
        let frames = [frame(3), frame(5), frame(7)];
        let shrunk: Vec<Frame> = frames.iter().map(|f| f.shrunk(2)).collect();
        assert_eq!((shrunk[0].width, shrunk[0].height), (3, 2));
        // Pixel (1, 1) of the shrunk frame is pixel (2, 2) of the frame.
        assert_eq!(shrunk[1].rgb[(3 + 1) * 3], frames[1].rgb[(2 * 7 + 2) * 3]);
        assert_eq!(contact_sheet(&shrunk, 2, 1), contact_sheet(&frames, 2, 2));
        assert_ne!(contact_sheet(&shrunk, 2, 1), contact_sheet(&frames, 2, 1));
    }

    fn hand_pixels(f: &Frame) -> usize {
        f.hand_pixels()
    }

    #[test]
    fn frames_show_the_hand_and_repeat_exactly() {
        for hand in Hand::all() {
            let mut sim = Simulation::hand(hand, Quality::Fast).expect("scene");
            let mid: Vec<f64> = hand
                .spec()
                .joints
                .iter()
                .map(|j| (j.min_deg + j.max_deg) / 2.0)
                .collect();
            sim.set_posture(hand, &mid).expect("posture");
            let mut r = Renderer::new(&sim, 320, 240).expect("renderer");
            let a = r.render(&mut sim).expect("frame");
            let b = r.render(&mut sim).expect("frame");
            assert_eq!(a, b, "{hand:?}: the same state rendered differently");
            let n = hand_pixels(&a);
            assert!(
                n > 320 * 240 / 100,
                "{hand:?}: only {n} hand-coloured pixels"
            );
            let first = &a.rgb[..3];
            assert!(
                a.rgb.chunks_exact(3).any(|p| p != first),
                "{hand:?}: a flat image"
            );
        }
    }

    /// Where a point of the palm (in the palm frame, metres) projects through the hand's
    /// `front` camera (its pose as the hand file gives it, MuJoCo's default 45° vertical field of
    /// view; the palm is not rotated in the scene): the share of hand-coloured pixels in the
    /// 9 × 9 block around it, and the four corners' colours (sky and floor).
    fn palm_block(hand: Hand, f: &Frame, point: [f64; 3]) -> (f64, [[u8; 3]; 4]) {
        let (w, h) = (f.width, f.height);
        let palm = hand.spec().sim.palm;
        let front = hand
            .spec()
            .sim
            .cameras
            .iter()
            .find(|c| c.name == "front")
            .expect("front camera");
        let cam = [
            palm[0] + front.pos[0],
            palm[1] + front.pos[1],
            palm[2] + front.pos[2],
        ];
        let norm = |v: [f64; 3]| {
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            [v[0] / n, v[1] / n, v[2] / n]
        };
        let a = &front.xyaxes;
        let x = norm([a[0], a[1], a[2]]);
        let y = norm([a[3], a[4], a[5]]);
        // The camera looks along −z, z = x × y.
        let z = [
            x[1] * y[2] - x[2] * y[1],
            x[2] * y[0] - x[0] * y[2],
            x[0] * y[1] - x[1] * y[0],
        ];
        let point = [palm[0] + point[0], palm[1] + point[1], palm[2] + point[2]];
        let d = [point[0] - cam[0], point[1] - cam[1], point[2] - cam[2]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let depth = -dot(d, z);
        let focal = f64::from(h) / 2.0 / (22.5f64).to_radians().tan();
        let u = f64::from(w) / 2.0 + focal * dot(d, x) / depth;
        let v = f64::from(h) / 2.0 - focal * dot(d, y) / depth;
        let pixel = |px: u32, py: u32| {
            let k = ((py * w + px) * 3) as usize;
            [f.rgb[k], f.rgb[k + 1], f.rgb[k + 2]]
        };
        let (u, v) = (u.round() as u32, v.round() as u32);
        let block: Vec<[u8; 3]> = (v - 4..=v + 4)
            .flat_map(|py| (u - 4..=u + 4).map(move |px| (px, py)))
            .map(|(px, py)| pixel(px, py))
            .collect();
        let white = block.iter().filter(|p| is_hand_colour(**p)).count();
        let corners =
            [(2, 2), (w - 3, 2), (2, h - 3), (w - 3, h - 3)].map(|(px, py)| pixel(px, py));
        (white as f64 / block.len() as f64, corners)
    }

    #[test]
    fn the_real_shadow_hand_is_white_where_its_palm_projects() {
        let hand = Hand::named("shadow").expect("bundled");
        let mut sim = Simulation::hand(hand, Quality::Default).expect("scene");
        let straight: Vec<f64> = hand
            .spec()
            .joints
            .iter()
            .map(|j| j.min_deg.max(0.0))
            .collect();
        sim.set_posture(hand, &straight).expect("posture");
        let mut r = Renderer::new(&sim, 320, 240).expect("renderer");
        let f = r.render(&mut sim).expect("frame");
        // A point of the palm's front face, and one 14 cm beside it.
        assert_palm_shown(
            hand,
            &f,
            [0.011, -0.0111, 0.038],
            [0.15, -0.0111, 0.038],
            0.8,
        );
    }

    /// The palm's block at `palm` at least `min_share` hand-coloured; the negative controls: the
    /// block at `beside` (off the hand) under 20 %, and no corner (sky, floor) hand-coloured.
    fn assert_palm_shown(hand: Hand, f: &Frame, palm: [f64; 3], beside: [f64; 3], min_share: f64) {
        let (share, corners) = palm_block(hand, f, palm);
        assert!(
            share >= min_share,
            "the palm: {share:.2} of its block hand-coloured"
        );
        let (off, _) = palm_block(hand, f, beside);
        assert!(off < 0.2, "beside the palm: {off:.2} hand-coloured");
        for c in corners {
            assert!(!is_hand_colour(c), "a corner {c:?} taken for the hand");
        }
    }

    #[test]
    fn the_real_icub_hand_holding_a_grasp_is_where_its_palm_projects() {
        // The first grasp of the bundled iCub dataset, its object at its recorded pose.
        let hand = Hand::named("icub").expect("bundled");
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/icub.csv");
        let text = std::fs::read_to_string(&path).expect("data/icub.csv");
        let row: Vec<f64> = text
            .lines()
            .find(|l| l.starts_with(|c: char| c.is_ascii_digit()))
            .expect("a grasp")
            .split(',')
            .map(|v| v.parse().expect("a number"))
            .collect();
        let columns = hand.spec().joints.len();
        let (degrees, pose) = (&row[2..2 + columns], &row[2 + columns..]);
        let pose: [f64; 7] = pose.try_into().expect("a pose");
        let object = crate::catalogue::object(row[0] as u8).expect("an object");
        let mut scene =
            crate::grasp::GraspScene::with_quality(hand, object, Quality::Default).expect("scene");
        scene.set_state(degrees, &pose);
        let mut r = scene.renderer(320, 240).expect("renderer");
        let f = scene.frame(&mut r).expect("frame");
        // A point of the palm's face at its heel, beside the wrist (the object is held in
        // front of the middle of the palm, the thumb's base further along the fingers).
        // The mesh's screws and ridges shade some pixels darker than the colour test takes.
        assert_palm_shown(hand, &f, [-0.005, -0.0045, 0.0], [0.09, -0.0045, 0.0], 0.6);
    }
}
