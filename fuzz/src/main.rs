//! A stable-Rust stand-in for `cargo fuzz` (issue 5): seeded,
//! structure-aware mutation of OBJ, PLY and glTF inputs (fed to
//! `rayorder_scene::load_scene` through a file, the loaders' only entry
//! point) and of the CLI's camera and size values, for a bounded time.
//!
//! - **Seeds** are generated from the small built-in scenes (no copies of
//!   any scene file), plus the committed corpus under `fuzz/corpus/TARGET/`.
//! - **Coverage guidance**: when built with SanitizerCoverage's 8-bit
//!   counters (stable codegen flags, see `scripts/fuzz`), an input that
//!   lights a new (edge, hit-count bucket) pair joins the corpus, as in
//!   libFuzzer. Without them, a new *outcome* (error variant and message
//!   shape, or the load report's shape) does.
//! - **Findings**: a panic (caught), an input slower than `--hang-ms`, or a
//!   single allocation above `--max-alloc-mb` (a counting global allocator
//!   that also refuses anything above 4 GiB rather than letting the
//!   machine swap) is written to `fuzz/out/TARGET/` and counted.
//!
//! Usage: `fuzz [--target obj|ply|gltf|cli|all] [--seconds S] [--seed N]
//! [--save] [--minimize] [--hang-ms MS] [--max-alloc-mb MB]`. `--save`
//! writes new-coverage inputs of at most 4 KiB to the corpus; `--minimize`
//! replays the corpus smallest first and deletes what adds no coverage.

#[path = "../../crates/cli/src/parse.rs"]
mod parse;
#[cfg(test)]
mod replay;

use glam::Vec3;
use rayorder_core::camera::Camera;
use rayorder_core::schedule::tiles::{plan_tiles, TileLimits};
use rayorder_core::settings::FrameSettings;
use rayorder_scene::{Scene, SceneError};
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::HashSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

// ---------------------------------------------------------------- allocator

/// Counts the largest single allocation and refuses absurd ones.
struct Counting;

static LARGEST: AtomicUsize = AtomicUsize::new(0);
const REFUSE: usize = 4 << 30;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        if layout.size() > REFUSE {
            return std::ptr::null_mut();
        }
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        if new_size > REFUSE {
            return std::ptr::null_mut();
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

// ----------------------------------------------------------------- coverage

/// The counter arrays of every instrumented module, as `(start, len)`.
static REGIONS: std::sync::Mutex<Vec<(usize, usize)>> = std::sync::Mutex::new(Vec::new());

/// Called by SanitizerCoverage's module constructors (`-sanitizer-coverage-
/// inline-8bit-counters`) with each module's counter array, before `main`.
///
/// # Safety
/// Called by the instrumentation with a valid `[start, stop)` range.
#[no_mangle]
pub unsafe extern "C" fn __sanitizer_cov_8bit_counters_init(start: *mut u8, stop: *mut u8) {
    if let Ok(mut r) = REGIONS.lock() {
        r.push((start as usize, stop as usize - start as usize));
    }
}

/// `-sanitizer-coverage-pc-table` companion; unused.
///
/// # Safety
/// Called by the instrumentation.
#[no_mangle]
pub unsafe extern "C" fn __sanitizer_cov_pcs_init(_start: *const usize, _stop: *const usize) {}

/// Every counter array.
fn regions() -> Vec<&'static mut [u8]> {
    let r = REGIONS.lock().map(|r| r.clone()).unwrap_or_default();
    // SAFETY: the instrumentation's counter arrays live for the whole
    // program, do not overlap, and this fuzzer is single-threaded.
    r.into_iter().map(|(p, n)| unsafe { std::slice::from_raw_parts_mut(p as *mut u8, n) }).collect()
}

/// AFL's hit-count buckets.
fn bucket(c: u8) -> u8 {
    match c {
        0 => 0,
        1 => 1,
        2 => 2,
        3 => 3,
        4..=7 => 4,
        8..=15 => 5,
        16..=31 => 6,
        32..=127 => 7,
        _ => 8,
    }
}

/// The (edge, bucket) pairs seen so far: one bit per bucket per edge.
struct Coverage {
    regions: Vec<&'static mut [u8]>,
    seen: Vec<u16>,
}

impl Coverage {
    fn new() -> Self {
        let regions = regions();
        let len = regions.iter().map(|r| r.len()).sum();
        Coverage { regions, seen: vec![0; len] }
    }
    fn reset(&mut self) {
        for r in &mut self.regions {
            r.fill(0);
        }
    }
    /// Records the last execution's counters; true when something was new.
    fn record(&mut self) -> bool {
        let mut new = false;
        for (c, s) in self.regions.iter().flat_map(|r| r.iter()).zip(self.seen.iter_mut()) {
            if *c != 0 {
                let bit = 1u16 << bucket(*c);
                if *s & bit == 0 {
                    *s |= bit;
                    new = true;
                }
            }
        }
        new
    }
    fn edges(&self) -> usize {
        self.seen.iter().filter(|s| **s != 0).count()
    }
}

// ---------------------------------------------------------------------- rng

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
    fn chance(&mut self, one_in: u64) -> bool {
        self.next().is_multiple_of(one_in)
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

// -------------------------------------------------------------------- seeds

fn builtin(name: &str) -> Scene {
    rayorder_scene::builtin::build(name).unwrap_or_else(|e| panic!("built-in {name}: {e}"))
}

fn obj_seeds() -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    for name in ["plane", "box-inside", "corner"] {
        let mut bytes = Vec::new();
        rayorder_scene::export::write_obj(&builtin(name), &mut bytes).expect("export");
        out.push(bytes);
    }
    // Hand-written shapes the exporter does not produce: polygons, negative
    // indices, texture coordinates, groups, a material library reference.
    out.push(
        b"o quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\ng g1\ns 1\nusemtl m\n\
          f 1/1/1 2/2/1 3/3/1 4/1/1\nf -4 -3 -2\nmtllib missing.mtl\n"
            .to_vec(),
    );
    out
}

fn triangles_of(name: &str, max: usize) -> Vec<[Vec3; 3]> {
    builtin(name).triangles.iter().take(max).map(|t| t.positions).collect()
}

fn ply_seed(tris: &[[Vec3; 3]], binary: bool) -> Vec<u8> {
    let format = if binary { "binary_little_endian" } else { "ascii" };
    let mut out = format!(
        "ply\nformat {format} 1.0\ncomment rayorder fuzz seed\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        tris.len() * 3,
        tris.len()
    )
    .into_bytes();
    for t in tris {
        for v in t {
            if binary {
                for c in v.to_array() {
                    out.extend(c.to_le_bytes());
                }
            } else {
                out.extend(format!("{} {} {}\n", v.x, v.y, v.z).bytes());
            }
        }
    }
    for i in 0..tris.len() as i32 {
        if binary {
            out.push(3);
            for k in 0..3 {
                out.extend((3 * i + k).to_le_bytes());
            }
        } else {
            out.extend(format!("3 {} {} {}\n", 3 * i, 3 * i + 1, 3 * i + 2).bytes());
        }
    }
    out
}

fn ply_seeds() -> Vec<Vec<u8>> {
    let t = triangles_of("corner", 24);
    vec![ply_seed(&t, false), ply_seed(&t, true), ply_seed(&triangles_of("plane", 8), false)]
}

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

fn base64(bytes: &[u8]) -> String {
    let mut s = String::new();
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            if i <= chunk.len() {
                s.push(B64[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A glTF document for `tris` (positions and u16 indices in one buffer)
/// with the buffer as a data URI, or as a GLB with a BIN chunk.
fn gltf_seed(tris: &[[Vec3; 3]], glb: bool) -> Vec<u8> {
    let mut bin = Vec::new();
    let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    for v in tris.iter().flatten() {
        lo = lo.min(*v);
        hi = hi.max(*v);
        for c in v.to_array() {
            bin.extend(c.to_le_bytes());
        }
    }
    let pos_len = bin.len();
    for i in 0..tris.len() * 3 {
        bin.extend((i as u16).to_le_bytes());
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let uri =
        if glb { String::new() } else { format!(r#","uri":"data:application/octet-stream;base64,{}""#, base64(&bin)) };
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0,"translation":[0.5,0,0],"children":[1]}},{{"mesh":0,"scale":[1,2,1]}}],
"cameras":[{{"type":"perspective","perspective":{{"yfov":0.8,"znear":0.01}}}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1,"mode":4,"material":0}}]}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.5,0.6,0.7,1]}}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}},{{"bufferView":1,"componentType":5123,"count":{n},"type":"SCALAR"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{pos_len}}},{{"buffer":0,"byteOffset":{pos_len},"byteLength":{ilen}}}],
"buffers":[{{"byteLength":{blen}{uri}}}]}}"#,
        lo.x,
        lo.y,
        lo.z,
        hi.x,
        hi.y,
        hi.z,
        n = tris.len() * 3,
        ilen = tris.len() * 6,
        blen = bin.len(),
    );
    if !glb {
        return json.into_bytes();
    }
    let mut j = json.into_bytes();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let total = 12 + 8 + j.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(j);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(bin);
    out
}

fn gltf_seeds() -> Vec<Vec<u8>> {
    let t = triangles_of("corner", 12);
    vec![gltf_seed(&t, false), gltf_seed(&t, true)]
}

fn cli_seeds() -> Vec<Vec<u8>> {
    // One case per line: eye, target, up, vfov, width, height, spp, a
    // `--light` value, then `--tile`, `--tile-rect` and `--memory-budget`.
    vec![
        b"3.4,2.8,3.4\n0.8,0.6,0.8\n0,1,0\n45\n1024\n1024\n16\ndirectional:0.3,-1,0.2:2".to_vec(),
        b"0,2,5\n0,0,0\n0,1,0\n50\n3840\n2160\n16\n\n\n\n512M".to_vec(),
        b"0,2,5\n0,0,0\n0,1,0\n50\n640\n480\n4\n\n7x5\n100,50,33,21\n64K".to_vec(),
        b"0,0,5\n0,0,0\n0,1,0\n60\n1\n1\n0\npoint:-5,-5,0:40:1,0.9,0.8:12".to_vec(),
        b"-1e3, 2 ,3\n1,2,3\n0,0,1\n179.9\n16384\n7\n4096\nspot:0,4,0:0,-1,0:30:1,1,1:10,40".to_vec(),
    ]
}

// ---------------------------------------------------------------- mutation

const INTERESTING_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "3",
    "255",
    "256",
    "65535",
    "65536",
    "2147483647",
    "2147483648",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "99999999999999999999",
    "-2147483648",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e39",
    "-1e39",
    "1e-45",
    "3.4028235e38",
    "0.1",
    "1e308",
    "",
    "+",
    "-",
    ".",
    "1e",
    "0x10",
    "7,",
    "1 2",
];

const OBJ_LINES: &[&str] = &[
    "v 0 0 0",
    "v 1e39 0 0",
    "v nan 0 0",
    "vt 0.5 0.5",
    "vn 0 0 1",
    "f 1 2 3",
    "f 1 1 1",
    "f -1 -2 -3",
    "f 0 1 2",
    "f 1/1/1 2/2/2 3/3/3",
    "f 1//1 2//1 3//1",
    "f 1 2 3 4 5 6 7 8 9",
    "f 4294967295 1 2",
    "f 1",
    "f",
    "usemtl nothing",
    "mtllib ../../../etc/passwd",
    "mtllib missing.mtl",
    "o x",
    "g a b",
    "s off",
    "l 1 2",
    "p 1",
    "# comment",
    "\\",
];

const PLY_HEADER_LINES: &[&str] = &[
    "element vertex 0",
    "element vertex 4294967295",
    "element vertex 18446744073709551615",
    "element face 99999999999",
    "element face -1",
    "property double x",
    "property uchar red",
    "property list uint int vertex_indices",
    "property list uchar uint vertex_index",
    "property list int float vertex_indices",
    "format binary_big_endian 1.0",
    "format ascii 2.0",
    "obj_info x",
    "comment",
    "end_header",
];

const JSON_VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "4294967295",
    "1e20",
    "null",
    "true",
    "\"x\"",
    "[]",
    "{}",
    "5120",
    "5121",
    "5122",
    "5125",
    "5126",
    "\"VEC2\"",
    "\"MAT4\"",
    "\"SCALAR\"",
    "0.5",
    "[0,0,0]",
    "[1e39,0,0]",
    "\"data:,\"",
    "\"../x.bin\"",
    "\"/etc/passwd\"",
    "\"data:application/octet-stream;base64,AAAA\"",
];

fn is_num(b: u8) -> bool {
    b.is_ascii_digit() || b == b'-' || b == b'.' || b == b'e' || b == b'+'
}

/// Replaces one number-like token with an interesting value.
fn mutate_number(data: &mut Vec<u8>, rng: &mut Rng, values: &[&str]) -> bool {
    let starts: Vec<usize> =
        (0..data.len()).filter(|&i| data[i].is_ascii_digit() && (i == 0 || !is_num(data[i - 1]))).collect();
    if starts.is_empty() {
        return false;
    }
    let s = *rng.pick(&starts);
    let mut e = s;
    while e < data.len() && is_num(data[e]) {
        e += 1;
    }
    let v = rng.pick(values).as_bytes().to_vec();
    data.splice(s..e, v);
    true
}

/// Byte-level havoc: flips, sets, inserts, deletes, duplicates, truncates.
fn havoc(data: &mut Vec<u8>, rng: &mut Rng) {
    for _ in 0..1 + rng.below(4) {
        let n = data.len();
        match rng.below(7) {
            0 if n > 0 => {
                let i = rng.below(n);
                data[i] ^= 1 << rng.below(8);
            }
            1 if n > 0 => {
                let i = rng.below(n);
                data[i] = *rng.pick(&[0u8, 0xff, 0x7f, 0x80, b'\n', b' ', b'/', b'-', b'9']);
            }
            2 => {
                let i = rng.below(n + 1);
                let b = rng.next() as u8;
                data.insert(i, b);
            }
            3 if n > 1 => {
                let i = rng.below(n);
                let len = 1 + rng.below((n - i).min(64));
                data.drain(i..i + len);
            }
            4 if n > 1 => {
                let i = rng.below(n);
                let len = 1 + rng.below((n - i).min(256));
                let chunk = data[i..i + len].to_vec();
                let at = rng.below(data.len() + 1);
                data.splice(at..at, chunk);
            }
            5 if n > 0 => data.truncate(rng.below(n)),
            _ if n >= 4 => {
                // A little-endian u32 at a random offset set to an edge value.
                let i = rng.below(n - 3);
                let v = *rng.pick(&[0u32, 1, 0x7fff_ffff, 0xffff_ffff, 0x8000_0000, 0x0100_0000]);
                data[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
            _ => {}
        }
    }
}

/// Line-level edits of a text format: delete, duplicate, swap, insert one
/// of `lines` (after the header when `header_end` is given... or in it).
fn mutate_lines(data: &mut Vec<u8>, rng: &mut Rng, lines: &[&str]) {
    let text = String::from_utf8_lossy(data).into_owned();
    let mut ls: Vec<String> = text.lines().map(str::to_string).collect();
    let n = ls.len();
    match rng.below(5) {
        0 if n > 0 => {
            ls.remove(rng.below(n));
        }
        1 if n > 0 => {
            let l = ls[rng.below(n)].clone();
            ls.insert(rng.below(n + 1), l);
        }
        2 if n > 1 => {
            let (a, b) = (rng.below(n), rng.below(n));
            ls.swap(a, b);
        }
        3 if n > 0 => {
            // Repeat a line many times (large counts, long files).
            let l = ls[rng.below(n)].clone();
            let at = rng.below(n + 1);
            for _ in 0..1 + rng.below(200) {
                ls.insert(at, l.clone());
            }
        }
        _ => {
            let at = rng.below(n + 1);
            ls.insert(at, rng.pick(lines).to_string());
        }
    }
    *data = ls.join("\n").into_bytes();
    data.push(b'\n');
}

fn mutate(target: Target, input: &[u8], corpus: &[Vec<u8>], rng: &mut Rng) -> Vec<u8> {
    let mut data = input.to_vec();
    // Splice with another corpus entry now and then (libFuzzer's crossover).
    if rng.chance(16) && !corpus.is_empty() {
        let other = rng.pick(corpus);
        let cut = rng.below(data.len() + 1);
        let from = rng.below(other.len() + 1);
        data.truncate(cut);
        data.extend_from_slice(&other[from..]);
    }
    for _ in 0..1 + rng.below(3) {
        match (target, rng.below(4)) {
            (Target::Obj, 0) => mutate_lines(&mut data, rng, OBJ_LINES),
            (Target::Obj, 1) | (Target::Ply, 1) | (Target::Cli, 1) => {
                mutate_number(&mut data, rng, INTERESTING_NUMBERS);
            }
            (Target::Ply, 0) => {
                // Header edits: keep the body bytes as they are.
                let end = data.windows(10).position(|w| w == b"end_header").map(|p| p + 10);
                if let Some(end) = end {
                    let mut head = data[..end].to_vec();
                    mutate_lines(&mut head, rng, PLY_HEADER_LINES);
                    let body = data[(end + 1).min(data.len())..].to_vec();
                    data = head;
                    data.extend(body);
                } else {
                    havoc(&mut data, rng);
                }
            }
            (Target::Gltf, 0) | (Target::Gltf, 1) => {
                mutate_number(&mut data, rng, JSON_VALUES);
            }
            (Target::Gltf, 2) => {
                // Delete or duplicate a JSON key's entry ("key":...,).
                let quotes: Vec<usize> = (0..data.len()).filter(|&i| data[i] == b'"').collect();
                if quotes.len() >= 2 {
                    let a = quotes[rng.below(quotes.len() - 1)];
                    let b = data[a..].iter().position(|&c| c == b',').map(|p| a + p + 1).unwrap_or(data.len());
                    if rng.chance(2) {
                        data.drain(a..b);
                    } else {
                        let chunk = data[a..b].to_vec();
                        data.splice(a..a, chunk);
                    }
                }
            }
            (Target::Cli, 0) => {
                let mut lines: Vec<Vec<u8>> = data.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
                let i = rng.below(lines.len());
                let choices: &[&[u8]] =
                    &[b",", b",,", b" ", b"1,2", b"1,2,3,4", b"\xff", b"\t", b"0,0,0", b"1e39,0,0", b"-0,-0,-0"];
                let extra: &[u8] = rng.pick::<&[u8]>(choices);
                lines[i].extend_from_slice(extra);
                data = lines.join(&b'\n');
            }
            _ => havoc(&mut data, rng),
        }
    }
    data.truncate(1 << 20);
    data
}

// ------------------------------------------------------------------ targets

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    Obj,
    Ply,
    Gltf,
    Cli,
}

impl Target {
    fn name(self) -> &'static str {
        match self {
            Target::Obj => "obj",
            Target::Ply => "ply",
            Target::Gltf => "gltf",
            Target::Cli => "cli",
        }
    }
    fn seeds(self) -> Vec<Vec<u8>> {
        match self {
            Target::Obj => obj_seeds(),
            Target::Ply => ply_seeds(),
            Target::Gltf => gltf_seeds(),
            Target::Cli => cli_seeds(),
        }
    }
    /// The extension of an input file (glTF: `.glb` for binary inputs).
    fn extension(self, data: &[u8]) -> &'static str {
        match self {
            Target::Obj => "obj",
            Target::Ply => "ply",
            Target::Gltf if data.starts_with(b"glTF") => "glb",
            Target::Gltf => "gltf",
            Target::Cli => "txt",
        }
    }
}

/// The shape of an outcome, without the numbers in it: the fallback
/// novelty signal when the build has no coverage counters.
fn outcome_shape(r: &Result<Scene, SceneError>) -> String {
    let text = match r {
        Ok(s) => format!(
            "ok tris>{} dropped>{} nonfinite>{} fanned>{} warnings {} mats {} cam {}",
            s.triangles.len().min(2),
            s.report.dropped_triangles.min(1),
            s.report.dropped_non_finite.min(1),
            s.report.fanned_polygons.min(1),
            s.report.warnings.len().min(2),
            s.materials.len().min(3),
            s.camera.is_some()
        ),
        Err(e) => format!("{:?}", std::mem::discriminant(e)) + &e.to_string(),
    };
    text.chars().filter(|c| !c.is_ascii_digit()).take(160).collect()
}

/// One execution of the CLI target: the camera vectors through the CLI's
/// own parser, the numbers through `u32`/`f32` parsing as clap does, then
/// the frame settings and the camera basis that `rayorder render` checks.
fn run_cli(data: &[u8]) -> String {
    let text = String::from_utf8_lossy(data);
    let lines: Vec<&str> = text.split('\n').collect();
    let line = |i: usize| lines.get(i).copied().unwrap_or("");
    let eye = parse::parse_vec3(line(0));
    let target = parse::parse_vec3(line(1));
    let up = parse::parse_vec3(line(2));
    let vfov = line(3).trim().parse::<f32>();
    let width = line(4).trim().parse::<u32>();
    let height = line(5).trim().parse::<u32>();
    let spp = line(6).trim().parse::<u32>();
    // A light value, as `--light` parses it (absent: no light given).
    let light = match line(7) {
        "" => "none".to_string(),
        spec => match parse::parse_light(spec) {
            Ok(l) => format!("light {:?}", std::mem::discriminant(&l.kind)),
            Err(_) => "light err".to_string(),
        },
    };
    let mut shape = format!(
        "{light} {} {} {} {} {} {} {}",
        eye.is_ok(),
        target.is_ok(),
        up.is_ok(),
        vfov.is_ok(),
        width.is_ok(),
        height.is_ok(),
        spp.is_ok()
    );
    // The tile flags, as `--tile`, `--tile-rect` and `--memory-budget` parse them.
    let tile = (!line(8).is_empty()).then(|| parse::parse_tile_size(line(8)));
    let region = (!line(9).is_empty()).then(|| parse::parse_tile_rect(line(9)));
    let budget = (!line(10).is_empty()).then(|| parse::parse_bytes(line(10)));
    // Only inputs that give a tile flag have the tile words in their shape
    // (the outcomes recorded before the tile flags keep theirs).
    let tiled = tile.is_some() || region.is_some() || budget.is_some();
    if tiled {
        shape += &format!(
            " tile {:?} {:?} {:?}",
            tile.as_ref().map(Result::is_ok),
            region.as_ref().map(Result::is_ok),
            budget.as_ref().map(Result::is_ok)
        );
    }
    // The order, as `--order` parses it (a fixed order or `auto`); only
    // inputs that give one have the word in their shape.
    if !line(11).is_empty() {
        shape += match parse::parse_order(line(11)) {
            Ok(parse::OrderChoice::Auto) => " order auto",
            Ok(parse::OrderChoice::Fixed(_)) => " order fixed",
            Err(_) => " order err",
        };
    }
    if let (Ok(w), Ok(h), Ok(spp)) = (width, height, spp) {
        let settings = FrameSettings {
            width: w,
            height: h,
            spp,
            tile: tile.and_then(Result::ok),
            region: region.and_then(Result::ok),
            memory_budget: budget.and_then(Result::ok),
            ..Default::default()
        };
        shape += &format!(" settings {}", settings.validate().is_ok());
        if settings.validate().is_ok() {
            // The tile plan covers the region exactly, each tile within the
            // forced size, or it is refused with a message.
            let limits = TileLimits {
                max_binding_bytes: 128 << 20,
                max_batch_rays: 1 << 22,
                fused_trace: false,
                device_memory: None,
            };
            match plan_tiles(&settings, Default::default(), &limits) {
                Ok(plan) => {
                    let covered: u64 = plan.tiles.iter().map(|t| t.pixels()).sum();
                    assert_eq!(covered, settings.region().pixels(), "tiles do not cover {settings:?}");
                    for t in &plan.tiles {
                        assert!(t.inside(w, h) && !t.is_empty(), "tile {t} outside {w}x{h}");
                        assert!(t.width <= plan.tile.width && t.height <= plan.tile.height);
                    }
                    if tiled {
                        shape += " tiles ok";
                    }
                }
                Err(e) => {
                    assert!(!e.to_string().is_empty());
                    if tiled {
                        shape += " tiles refused";
                    }
                }
            }
        }
        if let (Ok(eye), Ok(target), Ok(up), Ok(vfov_deg), Ok(())) = (eye, target, up, vfov, settings.validate()) {
            let camera = Camera { eye, target, up, vfov_deg };
            match camera.basis(w, h) {
                Ok(b) => {
                    // The rays of the four corner pixels must be finite.
                    for (x, y) in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)] {
                        let d = b.primary_dir(x, y);
                        assert!(d.is_finite(), "non-finite primary direction {d:?} for {camera:?} at {w}x{h}");
                    }
                    shape += " basis ok";
                }
                Err(e) => shape += &format!(" basis err {:?}", std::mem::discriminant(&e)),
            }
        }
    }
    shape
}

struct Stats {
    execs: u64,
    corpus: usize,
    findings: usize,
    largest_alloc: usize,
    slowest: Duration,
}

#[allow(clippy::too_many_arguments)]
fn fuzz(target: Target, seconds: f64, seed: u64, save: bool, hang: Duration, max_alloc: usize, root: &Path) -> Stats {
    let corpus_dir = root.join("corpus").join(target.name());
    let out_dir = root.join("out").join(target.name());
    let work = std::env::temp_dir().join(format!("rayorder-fuzz-{}-{}", std::process::id(), target.name()));
    std::fs::create_dir_all(&work).expect("work dir");
    let mut corpus = target.seeds();
    if let Ok(entries) = std::fs::read_dir(&corpus_dir) {
        let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        paths.sort();
        for p in paths {
            if let Ok(b) = std::fs::read(&p) {
                corpus.push(b);
            }
        }
    }
    let mut rng = Rng(seed ^ (target.name().len() as u64 * 0x1234_5678));
    let mut coverage = Coverage::new();
    let mut shapes: HashSet<String> = HashSet::new();
    let mut stats = Stats { execs: 0, corpus: corpus.len(), findings: 0, largest_alloc: 0, slowest: Duration::ZERO };
    let start = Instant::now();
    let mut queue: Vec<Vec<u8>> = corpus.clone(); // run every seed unmutated first
    let mut saved = 0usize;
    while start.elapsed().as_secs_f64() < seconds {
        let input = queue.pop().unwrap_or_else(|| {
            let base = corpus[rng.below(corpus.len())].clone();
            mutate(target, &base, &corpus, &mut rng)
        });
        let path = work.join(format!("input.{}", target.extension(&input)));
        if target != Target::Cli {
            std::fs::write(&path, &input).expect("write input");
        }
        LARGEST.store(0, Ordering::Relaxed);
        coverage.reset();
        let t0 = Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| match target {
            Target::Cli => run_cli(&input),
            _ => outcome_shape(&rayorder_scene::load_scene(&path)),
        }));
        let took = t0.elapsed();
        stats.execs += 1;
        stats.slowest = stats.slowest.max(took);
        let largest = LARGEST.load(Ordering::Relaxed);
        stats.largest_alloc = stats.largest_alloc.max(largest);
        let finding = match &result {
            Err(_) => Some("panic"),
            Ok(_) if took > hang => Some("hang"),
            Ok(_) if largest > max_alloc => Some("alloc"),
            Ok(_) => None,
        };
        let new_cov = coverage.record();
        let new_shape = result.as_ref().map(|s| shapes.insert(s.clone())).unwrap_or(false);
        if let Some(kind) = finding {
            stats.findings += 1;
            std::fs::create_dir_all(&out_dir).expect("out dir");
            let name = format!("{kind}-{:016x}.{}", fnv(&input), target.extension(&input));
            std::fs::write(out_dir.join(&name), &input).expect("write finding");
            eprintln!(
                "[{}] finding {kind}: {} ({took:?}, largest allocation {largest} B)",
                target.name(),
                out_dir.join(name).display()
            );
        } else if new_cov || (coverage.seen.is_empty() && new_shape) {
            corpus.push(input.clone());
            if save && input.len() <= 4 << 10 && saved < 150 {
                std::fs::create_dir_all(&corpus_dir).expect("corpus dir");
                let name = format!("{:016x}.{}", fnv(&input), target.extension(&input));
                let p = corpus_dir.join(name);
                if !p.exists() {
                    std::fs::write(p, &input).expect("write corpus");
                    saved += 1;
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    stats.corpus = corpus.len();
    println!(
        "{}: {} executions in {:.0} s ({:.0}/s), corpus {} (+{} saved), {} edges, {} outcome shapes, {} findings, \
         slowest {:?}, largest allocation {} KiB",
        target.name(),
        stats.execs,
        seconds,
        stats.execs as f64 / seconds,
        stats.corpus,
        saved,
        coverage.edges(),
        shapes.len(),
        stats.findings,
        stats.slowest,
        stats.largest_alloc >> 10
    );
    stats
}

/// Keeps the committed corpus small: replays the generated seeds, then the
/// corpus files smallest first, and deletes every file that adds no new
/// coverage (libFuzzer's `-merge=1`, in spirit). Needs the coverage build.
fn minimize(target: Target, root: &Path) -> (usize, usize) {
    let dir = root.join("corpus").join(target.name());
    let work = std::env::temp_dir().join(format!("rayorder-fuzz-min-{}-{}", std::process::id(), target.name()));
    std::fs::create_dir_all(&work).expect("work dir");
    let mut coverage = Coverage::new();
    assert!(!coverage.seen.is_empty(), "--minimize needs the coverage build (scripts/fuzz)");
    let run = |input: &[u8], coverage: &mut Coverage| {
        let path = work.join(format!("input.{}", target.extension(input)));
        if target != Target::Cli {
            std::fs::write(&path, input).expect("write input");
        }
        coverage.reset();
        let _ = catch_unwind(AssertUnwindSafe(|| match target {
            Target::Cli => run_cli(input),
            _ => outcome_shape(&rayorder_scene::load_scene(&path)),
        }));
        coverage.record()
    };
    for seed in target.seeds() {
        run(&seed, &mut coverage);
    }
    let mut files: Vec<(u64, PathBuf)> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| (e.metadata().map(|m| m.len()).unwrap_or(0), e.path())).collect())
        .unwrap_or_default();
    files.sort();
    let (mut kept, mut removed) = (0, 0);
    for (_, path) in files {
        let input = std::fs::read(&path).unwrap_or_default();
        if run(&input, &mut coverage) {
            kept += 1;
        } else {
            std::fs::remove_file(&path).expect("remove corpus file");
            removed += 1;
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    println!("{}: corpus minimized: kept {kept}, removed {removed}", target.name());
    (kept, removed)
}

fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut targets, mut seconds, mut seed, mut save) = (vec![], 60.0, 1u64, false);
    let (mut hang_ms, mut max_alloc_mb, mut min) = (2000u64, 256usize, false);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--target" => targets.push(value()),
            "--seconds" => seconds = value().parse().expect("--seconds"),
            "--seed" => seed = value().parse().expect("--seed"),
            "--hang-ms" => hang_ms = value().parse().expect("--hang-ms"),
            "--max-alloc-mb" => max_alloc_mb = value().parse().expect("--max-alloc-mb"),
            "--save" => save = true,
            "--minimize" => min = true,
            other => panic!("unknown argument {other}"),
        }
    }
    if targets.is_empty() || targets.iter().any(|t| t == "all") {
        targets = ["obj", "ply", "gltf", "cli"].map(String::from).to_vec();
    }
    // A panic that escapes a loader is a finding (caught per input and
    // saved); panics that a loader catches itself (its guard around a
    // third-party parser turns them into `SceneError::Parse`) are not.
    // Their messages are printed only with FUZZ_VERBOSE set.
    if std::env::var_os("FUZZ_VERBOSE").is_none() {
        std::panic::set_hook(Box::new(|_| {}));
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let c = Coverage::new();
    if c.seen.is_empty() {
        println!("coverage counters: none (outcome shapes only)");
    } else {
        println!("coverage counters: sancov 8-bit, {} modules, {} edges", c.regions.len(), c.seen.len());
    }
    drop(c);
    let mut findings = 0;
    for t in &targets {
        let target = match t.as_str() {
            "obj" => Target::Obj,
            "ply" => Target::Ply,
            "gltf" => Target::Gltf,
            "cli" => Target::Cli,
            other => panic!("unknown target {other}"),
        };
        if min {
            minimize(target, &root);
            continue;
        }
        let s = fuzz(target, seconds, seed, save, Duration::from_millis(hang_ms), max_alloc_mb << 20, &root);
        findings += s.findings;
    }
    std::process::exit(if findings == 0 { 0 } else { 1 });
}
