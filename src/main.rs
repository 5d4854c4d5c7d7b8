//! The `stoneweather` command line. Argument parsing and error reporting only:
//! the work is in `stoneweather::pipeline`.

// No function over 120 lines (clippy.toml).
#![warn(clippy::too_many_lines)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

mod cli;

use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use stoneweather::pipeline::limits;
use stoneweather::pipeline::slabs::defaults as slabs_defaults;
use stoneweather::pipeline::voxelize::defaults as voxelize_defaults;

/// Large blocks on huge pages ([`stoneweather::alloc`]): the same bytes, fewer
/// TLB misses in the weathering step.
#[global_allocator]
static ALLOC: stoneweather::alloc::HugePages = stoneweather::alloc::HugePages;

/// Weathered stone for asset pipelines: reads a production mesh, builds slabs
/// around its surface, weathers procedural stone inside them, and writes
/// OpenVDB, USD, glTF, OBJ and PLY for other tools.
#[derive(Parser, Debug)]
#[command(name = "stoneweather", version, about, long_about = None)]
struct Cli {
    /// Log detail (or RUST_LOG).
    #[arg(long, global = true, default_value = "warn",
          value_parser = ["off", "error", "warn", "info", "debug", "trace"])]
    log: String,
    /// Let asset references (glTF buffers, USD references, sublayers and
    /// payloads) reach files in this folder too; by default they must lie in
    /// the asset's own folder. Repeatable.
    #[arg(long, global = true, value_name = "DIR")]
    allow_path: Vec<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Describe a mesh file (counts, bounds, topology, units, up axis) or,
    /// for .vdb, each grid of an OpenVDB file.
    Inspect(InspectArgs),
    /// Read every grid of an OpenVDB file and write it again with our writer.
    Convert(ConvertArgs),
    /// Turn a mesh into an OpenVDB narrow-band level set (grid `surface`) or
    /// fog volume (grid `density`), signed by the generalized winding number so
    /// that open scans come out right.
    Voxelize(VoxelizeArgs),
    /// Build the cage of slabs around a mesh (section 4.1 of Dorsey et al.
    /// 1999): automatic, or an artist's quad mesh given with --cage, and write
    /// it (outer shell, inner shell, walls) as .obj or .usda.
    Slabs(SlabsArgs),
    /// Write a slice of a procedural stone's color through its unit cube
    /// (1 m of stone) as a PNG.
    Quarry(QuarryArgs),
    /// Compute per-vertex rain wetness, deposits and salt exposure of a mesh and
    /// write the mesh with them (PLY float properties or USD float primvars named
    /// wetness, deposit, salt, and vertex colors: red deposit, green salt, blue wetness).
    Exposure(ExposureArgs),
    /// Weather a mesh (Dorsey et al. 1999, section 4.3): exposure maps, cage of
    /// slabs, procedural stone, then moisture, dissolution, transport, crusts,
    /// iron and erosion over calibrated years. Writes DIR/report.json and the
    /// weathered asset: weathered.vdb, .usda, .glb, .obj and .ply (--outputs).
    Weather(cli::weather::WeatherArgs),
    /// Mesh a level set or fog grid of an OpenVDB file (ours, or one edited
    /// in Houdini): the grid `surface`, else the first level set, else
    /// `density` or the first fog volume; every other float grid becomes a
    /// per-vertex attribute and `Cd` the colours.
    Surface(SurfaceArgs),
    /// Render a reference frame of the stone (Dorsey et al. 1999, section 5):
    /// Monte Carlo subsurface scattering through a Fresnel boundary, written
    /// as a multi-layer EXR (beauty, direct, indirect, albedo, normal, depth,
    /// variance) with a PNG preview beside it.
    Render(cli::render::RenderArgs),
    /// Run the whole pipeline, as far as it exists, on an embedded default mesh.
    Demo(DemoArgs),
}

#[derive(Args, Debug)]
struct InspectArgs {
    /// A mesh (.obj, .ply, .gltf, .glb, .usd, .usda, .usdc, .usdz) or a .vdb.
    file: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct ConvertArgs {
    /// The .vdb to read.
    input: PathBuf,
    /// The .vdb to write (atomically).
    output: PathBuf,
    /// Codec of the value arrays.
    #[arg(long, value_enum, default_value_t = stoneweather::io::vdb::Codec::default())]
    codec: stoneweather::io::vdb::Codec,
    /// Store only active values (OpenVDB's active-mask compression).
    #[arg(long)]
    active_mask: bool,
    /// Store values as 16-bit halves.
    #[arg(long)]
    half: bool,
}

#[derive(Args, Debug)]
struct VoxelizeArgs {
    /// The mesh to voxelize.
    mesh: PathBuf,
    /// The .vdb to write (atomically).
    #[arg(short, long)]
    output: PathBuf,
    /// Edge of a voxel in meters.
    #[arg(long, conflicts_with = "dim")]
    voxel_size: Option<f64>,
    /// Voxels along the longest side of the bounding box.
    #[arg(long, default_value_t = voxelize_defaults::DIM)]
    dim: u32,
    /// Half-width of the narrow band in voxels (1 to 256).
    #[arg(long, default_value_t = voxelize_defaults::HALF_WIDTH, value_parser = limits::parse_half_width)]
    half_width: f64,
    /// Also activate every voxel inside the mesh, with its exact distance.
    #[arg(long)]
    fill_interior: bool,
    /// Write a fog volume: density 1 inside, ramping to 0 across the inner band.
    #[arg(long)]
    fog: bool,
    /// Store values as 16-bit halves.
    #[arg(long)]
    half: bool,
    /// Print a JSON summary.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct SlabsArgs {
    /// The mesh to wrap.
    mesh: PathBuf,
    /// The cage to write (.obj or .usda), atomically.
    #[arg(short, long)]
    output: PathBuf,
    /// About this many slabs (1 to 200,000).
    #[arg(long, conflicts_with = "slab_size", default_value_t = slabs_defaults::SLABS, value_parser = limits::parse_slabs)]
    slabs: u32,
    /// Slabs about this wide along the surface, meters.
    #[arg(long)]
    slab_size: Option<f64>,
    /// Inner depth below the surface: meters, or a percentage of the
    /// bounding-box diagonal (3%).
    #[arg(long, default_value_t = slabs_defaults::DEPTH, value_parser = stoneweather::pipeline::slabs::parse_length)]
    depth: stoneweather::slab::cage::Length,
    /// Outer margin above the surface: meters or a percentage (1.5%).
    #[arg(long, default_value_t = slabs_defaults::MARGIN, value_parser = stoneweather::pipeline::slabs::parse_length)]
    margin: stoneweather::slab::cage::Length,
    /// Voxels per slab along the surface (u and v), 2 to 256.
    #[arg(long, default_value_t = slabs_defaults::RESOLUTION, value_parser = limits::parse_resolution)]
    resolution: u32,
    /// Voxels per slab across the surface (w), 2 to 256; default: --resolution.
    #[arg(long, value_parser = limits::parse_resolution)]
    normal_resolution: Option<u32>,
    /// An artist's cage: an all-quad mesh (.obj, .usda, ...) to extrude.
    #[arg(long)]
    cage: Option<PathBuf>,
    /// Also fill the slab grids with density from the signed distance and
    /// report it.
    #[arg(long)]
    density: bool,
    /// Relax the automatic cage's inner shell exactly this many rounds
    /// (0: none): columns bend apart where they converge. Without it,
    /// a cage of about 300 slabs is built unrelaxed and with 10 and 20
    /// rounds, on shells 0.75, 0.6 and 0.5 of a cell above the surface,
    /// and keeps the one that covers the most (--json reports the rounds
    /// kept as relax_columns and the shell as shell_level); a fine cage
    /// (10,000 slabs), where relaxing covers less, is not relaxed
    /// (docs/benchmarks.md). With it, the three shells are still tried.
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=1000))]
    relax_columns: Option<u32>,
    /// Build the automatic cage again with twice the slabs until at
    /// least this fraction of the surface facing air lies in slabs
    /// (0.9999 for the whole surface to 1e-4), keeping the first cage
    /// that does, or the one that covers the most; --json lists every
    /// try as coverage_tries.
    #[arg(long, conflicts_with = "cage")]
    coverage: Option<f64>,
    /// With --coverage: no cage over this many slabs (nor over 500
    /// million voxels at --resolution); at least --slabs.
    #[arg(long, default_value_t = slabs_defaults::MAX_SLABS, requires = "coverage", value_parser = limits::parse_slabs)]
    max_slabs: u32,
    /// Print the measures as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct QuarryArgs {
    /// granite, marble, sandstone, limestone, or a stone file (TOML, see
    /// fixtures/stones/).
    #[arg(long)]
    stone: String,
    /// AXIS=VALUE: the plane of the slice, AXIS x, y or z, VALUE in [0, 1].
    #[arg(long, default_value = stoneweather::pipeline::quarry::defaults::SLICE)]
    slice: String,
    /// The seed that makes the stone reproducible.
    #[arg(long, default_value_t = stoneweather::pipeline::quarry::defaults::SEED)]
    seed: u64,
    /// Pixels along each side.
    #[arg(long, default_value_t = stoneweather::pipeline::quarry::defaults::SIZE)]
    size: u32,
    /// The .png to write (atomically).
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Args, Debug)]
struct ExposureArgs {
    /// The mesh to expose.
    mesh: PathBuf,
    /// The .ply or .usda to write (atomically).
    #[arg(short, long)]
    output: PathBuf,
    /// X,Y,Z: the direction the rain falls, in the mesh's frame (default: down
    /// the mesh's up axis, 0,-1,0 for a Y-up mesh).
    #[arg(long, allow_hyphen_values = true)]
    rain_dir: Option<String>,
    /// Rays per vertex toward the rain and toward the sky.
    #[arg(long, default_value_t = stoneweather::exposure::Options::DEFAULT_RAYS)]
    rays: usize,
    /// Take wetness, deposit and salt from the input mesh's vertex attributes
    /// or primvars where it has them.
    #[arg(long)]
    use_mesh_maps: bool,
    /// Print a JSON summary.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct SurfaceArgs {
    /// The .vdb to read.
    vdb: PathBuf,
    /// The mesh to write (atomically): .usda, .glb, .obj or .ply.
    #[arg(short, long)]
    output: PathBuf,
    /// The grid to mesh.
    #[arg(long)]
    grid: Option<String>,
    /// The value to cut at (default 0 for a level set, 0.5 for a fog volume).
    #[arg(long, allow_hyphen_values = true)]
    iso: Option<f64>,
    /// Decimate to at most this many triangles.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    target_triangles: Option<u64>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct DemoArgs {
    /// Where to write the outputs.
    #[arg(long, default_value = stoneweather::pipeline::demo::DEFAULT_OUT)]
    out: PathBuf,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return refuse_arguments(e),
    };
    let filter = match std::env::var("RUST_LOG") {
        Ok(v) if !v.trim().is_empty() => match log_filter(&v) {
            Ok(f) => f,
            Err(why) => {
                eprintln!("stoneweather: error: RUST_LOG {v:?}: {why}");
                return ExitCode::FAILURE;
            }
        },
        _ => tracing_subscriber::EnvFilter::new(&cli.log),
    };
    use std::io::IsTerminal;
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .init();
    // A reader that catches a third-party parser's panic reports it as one
    // error line; the default hook would print it and a backtrace first.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !stoneweather::io::guard::is_caught() {
            default_hook(info);
        }
    }));
    stoneweather::pipeline::interrupt::install();
    if let Err(e) = stoneweather::io::paths::allow(&cli.allow_path) {
        eprintln!("stoneweather: error: {e}");
        return ExitCode::FAILURE;
    }
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("stoneweather: error: {}", message(&e));
            if stoneweather::pipeline::interrupt::requested() {
                ExitCode::from(stoneweather::pipeline::interrupt::EXIT_STATUS)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::Inspect(args) => args.run(),
        Command::Convert(args) => args.run(),
        Command::Voxelize(args) => args.run(),
        Command::Slabs(args) => args.run(),
        Command::Quarry(args) => args.run(),
        Command::Exposure(args) => args.run(),
        Command::Weather(args) => args.run(),
        Command::Surface(args) => args.run(),
        Command::Render(args) => args.run(),
        Command::Demo(args) => args.run(),
    }
}

impl InspectArgs {
    fn run(self) -> Result<()> {
        let InspectArgs { file, json } = self;
        if is_vdb(&file) {
            let grids = stoneweather::io::vdb::read_vdb(&file)?;
            let report = stoneweather::pipeline::inspect_vdb::VdbReport::new(&grids);
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}\n{report}", file.display());
            }
        } else {
            let report = stoneweather::pipeline::inspect::MeshReport::of_file(&file)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!("{}\n{report}", file.display());
            }
        }
        Ok(())
    }
}

impl ConvertArgs {
    fn run(self) -> Result<()> {
        let ConvertArgs {
            input,
            output,
            codec,
            active_mask,
            half,
        } = self;
        use stoneweather::io::vdb::WriteOptions;
        let opts = WriteOptions {
            codec,
            active_mask,
            half,
        };
        let summary = stoneweather::pipeline::convert::run(&input, &output, &opts)?;
        println!("{}: {summary}", output.display());
        Ok(())
    }
}

impl VoxelizeArgs {
    fn run(self) -> Result<()> {
        let VoxelizeArgs {
            mesh,
            output,
            voxel_size,
            dim,
            half_width,
            fill_interior,
            fog,
            half,
            json,
        } = self;
        use stoneweather::pipeline::voxelize::{run, Job, Resolution};
        let resolution = match voxel_size {
            Some(s) => Resolution::VoxelSize(s),
            None => Resolution::Dim(dim),
        };
        let write = stoneweather::io::vdb::WriteOptions {
            half,
            ..Default::default()
        };
        let job = Job {
            input: mesh,
            output,
            resolution,
            half_width,
            fill_interior,
            fog,
            write,
        };
        let summary = run(&job)?;
        print_summary(&summary, json)
    }
}

impl SlabsArgs {
    fn run(self) -> Result<()> {
        let SlabsArgs {
            mesh,
            output,
            slabs,
            slab_size,
            depth,
            margin,
            resolution,
            normal_resolution,
            cage,
            density,
            relax_columns,
            coverage,
            max_slabs,
            json,
        } = self;
        use stoneweather::pipeline::slabs::{run, Job};
        use stoneweather::slab::cage::Target;
        let target = match slab_size {
            Some(s) => Target::Size(s),
            None => Target::Count(slabs),
        };
        let job = Job {
            input: mesh,
            output,
            target,
            depth,
            margin,
            resolution: [resolution, normal_resolution.unwrap_or(resolution)],
            cage,
            density,
            relax_columns,
            coverage,
            max_slabs,
        };
        let summary = run(&job)?;
        print_summary(&summary, json)
    }
}

impl QuarryArgs {
    fn run(self) -> Result<()> {
        let QuarryArgs {
            stone,
            slice,
            seed,
            size,
            output,
        } = self;
        let job = stoneweather::pipeline::quarry::Job {
            stone,
            seed,
            slice,
            size,
            output,
        };
        let name = stoneweather::pipeline::quarry::run(&job)?;
        println!("{}: {name}, slice {}", job.output.display(), job.slice);
        Ok(())
    }
}

impl ExposureArgs {
    fn run(self) -> Result<()> {
        let ExposureArgs {
            mesh,
            output,
            rain_dir,
            rays,
            use_mesh_maps,
            json,
        } = self;
        let rain_dir = rain_dir.map(|s| cli::weather::parse_vec3(&s)).transpose()?;
        let job = stoneweather::pipeline::exposure::Job {
            input: mesh,
            output,
            rain_dir,
            rays,
            use_mesh_maps,
        };
        let summary = stoneweather::pipeline::exposure::run(&job)?;
        print_summary(&summary, json)
    }
}

impl SurfaceArgs {
    fn run(self) -> Result<()> {
        let SurfaceArgs {
            vdb,
            output,
            grid,
            iso,
            target_triangles,
            json,
        } = self;
        let job = stoneweather::pipeline::surface::Job {
            input: vdb,
            output,
            grid,
            iso,
            target_triangles: target_triangles.map(|n| n as usize),
        };
        let summary = stoneweather::pipeline::surface::run(&job)?;
        print_summary(&summary, json)
    }
}

impl DemoArgs {
    fn run(self) -> Result<()> {
        let DemoArgs { out } = self;
        let summary = stoneweather::pipeline::demo::run(&out)?;
        println!("{summary}");
        Ok(())
    }
}

/// Prints `summary` as pretty JSON with `json`, else as its text.
pub(crate) fn print_summary<T: serde::Serialize + std::fmt::Display>(
    summary: &T,
    json: bool,
) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(summary)?);
    } else {
        println!("{summary}");
    }
    Ok(())
}

/// The levels a log directive may name.
const LOG_LEVELS: [&str; 6] = ["off", "error", "warn", "info", "debug", "trace"];

/// A `RUST_LOG` filter, each comma-separated directive a level or
/// `TARGET=LEVEL` (a bare word that is not a level would silently turn
/// every other log off).
fn log_filter(spec: &str) -> Result<tracing_subscriber::EnvFilter, String> {
    for d in spec.split(',').map(str::trim).filter(|d| !d.is_empty()) {
        let level = match d.split_once('=') {
            Some((target, level)) if !target.trim().is_empty() => level.trim(),
            _ => d,
        };
        if !LOG_LEVELS.contains(&level.to_ascii_lowercase().as_str()) {
            return Err(format!(
                "{d:?}: expected a level ({}) or TARGET=LEVEL, as stoneweather=debug",
                LOG_LEVELS.join(", ")
            ));
        }
    }
    tracing_subscriber::EnvFilter::try_new(spec).map_err(|e| e.to_string())
}

/// A command line clap refuses. A value out of its range or not of its
/// type is refused as the jobs refuse theirs, on one line, `FLAG VALUE:
/// expected ...`, with exit status 1; help, the version and a command line
/// of the wrong shape (an unknown subcommand or flag, a missing argument)
/// are clap's own, usage and exit status 2.
fn refuse_arguments(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    let line = match e.kind() {
        ErrorKind::ValueValidation | ErrorKind::InvalidValue => refused_value(&e),
        _ => None,
    };
    match line {
        Some(line) => {
            eprintln!("stoneweather: error: {line}");
            ExitCode::FAILURE
        }
        None => e.exit(),
    }
}

/// `FLAG VALUE: REASON` of a refused value, the reason the value parser's
/// own message or the values the flag takes.
fn refused_value(e: &clap::Error) -> Option<String> {
    use clap::error::{ContextKind, ContextValue};
    let text = |kind| match e.get(kind) {
        Some(ContextValue::String(s)) => Some(s.clone()),
        _ => None,
    };
    // "--resolution <RESOLUTION>": the flag as the user typed it.
    let arg = text(ContextKind::InvalidArg)?;
    let flag = arg.split_whitespace().next().unwrap_or(&arg).to_string();
    let value = text(ContextKind::InvalidValue)?;
    let value = if value.is_empty() || value.contains(char::is_whitespace) {
        format!("{value:?}")
    } else {
        value
    };
    let reason = match e.get(ContextKind::ValidValue) {
        Some(ContextValue::Strings(valid)) => format!("expected one of {}", valid.join(", ")),
        _ => {
            use std::error::Error;
            e.source().map(|s| s.to_string())?
        }
    };
    Some(format!("{flag} {value}: {reason}"))
}

/// The error and its causes on one line. Library errors already name their
/// cause in their own message, so a cause whose text is already there is not
/// repeated.
fn message(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if !text.contains(&part) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&part);
        }
    }
    text
}

fn is_vdb(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("vdb"))
}
