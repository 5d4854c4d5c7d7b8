//! `stoneweather weather`: its arguments and their parsing.

use crate::print_summary;
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;
use stoneweather::pipeline::limits;
use stoneweather::pipeline::weather::defaults as weather_defaults;

#[derive(Args, Debug)]
pub struct WeatherArgs {
    /// The mesh to weather.
    mesh: PathBuf,
    /// The output directory.
    #[arg(short, long)]
    output: PathBuf,
    /// granite, marble, sandstone, limestone, or a stone file (TOML).
    #[arg(long, default_value = weather_defaults::STONE)]
    stone: String,
    /// Pollution, rain and calibrated recession (Meierding 1993).
    #[arg(long, value_enum, default_value_t = weather_defaults::ENVIRONMENT)]
    environment: stoneweather::sim::Environment,
    /// Simulated years.
    #[arg(long, default_value_t = weather_defaults::YEARS)]
    years: f64,
    /// X,Y,Z: the direction the rain falls (default: down the up axis).
    #[arg(long, allow_hyphen_values = true)]
    rain_dir: Option<String>,
    /// The seed of the stone and of the erosion events.
    #[arg(long, default_value_t = weather_defaults::SEED)]
    seed: u64,
    /// About this many slabs (1 to 200,000).
    #[arg(long, default_value_t = weather_defaults::SLABS, value_parser = limits::parse_slabs)]
    slabs: u32,
    /// Build the cage again with twice the slabs (four times while far
    /// off) until at least this fraction of the surface facing air lies
    /// in slabs (0.9999: all of it to 1e-4), up to 20,000 slabs and 50
    /// million voxels; the report lists every try as coverage_tries.
    #[arg(long)]
    coverage: Option<f64>,
    /// The cage's inner depth below the surface, the deepest the erosion
    /// reaches: meters, or a percentage of the bounding-box diagonal (3%).
    /// The report's eroded_through is the share of columns eroded to it.
    #[arg(long, default_value_t = weather_defaults::DEPTH, value_parser = stoneweather::pipeline::slabs::parse_length)]
    depth: stoneweather::slab::cage::Length,
    /// Voxels per slab along the surface (u and v), 2 to 256.
    #[arg(long, default_value_t = weather_defaults::RESOLUTION, value_parser = limits::parse_resolution)]
    resolution: u32,
    /// Voxels per slab across the surface (w), 2 to 256; default: --resolution.
    #[arg(long, value_parser = limits::parse_resolution)]
    normal_resolution: Option<u32>,
    /// Scales the rates for art direction; 1 is the calibrated value.
    #[arg(long, default_value_t = weather_defaults::INTENSITY)]
    intensity: f64,
    /// PROCESS=GAIN,...: scales single processes on top of --intensity
    /// (erosion, dissolution, iron, salt, soot, sulfation; 0 to 1000, 0 off).
    #[arg(long)]
    gain: Option<String>,
    /// How the sub-steps of moisture and transport are taken. explicit:
    /// forward Euler, the water's κ and the solutes' D capped to what the
    /// sub-steps resolve, so water-carried results (iron, crusts without
    /// SO₂) change with --resolution. implicit: backward Euler at their
    /// physical values, those results held from --resolution 16 to 32, at
    /// some twenty times the simulation's time.
    #[arg(long, value_enum, default_value_t = weather_defaults::STEPPING)]
    stepping: stoneweather::sim::Stepping,
    /// Sub-steps of moisture and transport per step, 1 to 64 (explicit: at
    /// most, default 4; implicit: exactly, default 2).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=stoneweather::pipeline::weather::MAX_SUBSTEPS as i64))]
    substeps: Option<u32>,
    /// Take wetness, deposit and salt from the mesh's vertex attributes or
    /// primvars where it has them (each in [0, 1]), and the masks
    /// mask_erosion, mask_dissolution, mask_iron, mask_salt, mask_soot and
    /// mask_sulfation (0 to 1000, 0 off), each scaling its process where
    /// painted.
    #[arg(long)]
    use_mesh_maps: bool,
    /// Also write DIR/checkpoint.swck, the state at the end.
    #[arg(long)]
    checkpoint: bool,
    /// Also write DIR/checkpoint.swck every this many simulated years
    /// (atomically); implies --checkpoint.
    #[arg(long, value_name = "YEARS")]
    checkpoint_every: Option<f64>,
    /// Continue from a checkpoint of the same mesh and options to --years in all.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Voxel edge of the world grids and the surface, metres (default:
    /// the median slab voxel).
    #[arg(long)]
    voxel_size: Option<f64>,
    /// Store the world grids as 16-bit halves.
    #[arg(long)]
    half: bool,
    /// The files to write beside report.json, comma separated.
    #[arg(long, value_delimiter = ',', default_value = weather_defaults::OUTPUTS, value_parser = parse_output)]
    outputs: Vec<stoneweather::pipeline::outputs::Output>,
    /// Decimate the weathered surface to at most this many triangles
    /// (meshoptimizer's quadric collapse, weighing colour and minerals),
    /// keeping each vertex's attributes.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    target_triangles: Option<u64>,
    /// Also write the states after each of N equal spans of --years:
    /// DIR/weathered.NNNN.vdb (0000 the fresh stone) and, in
    /// weathered.usda, time samples in years that play the weathering.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=stoneweather::pipeline::weather::MAX_EPOCHS as i64))]
    epochs: Option<u32>,
    /// Also pack DIR/weathered.usdz: the stage and its .vdb files,
    /// uncompressed and 64-byte aligned as USDZ requires.
    #[arg(long)]
    usdz: bool,
    /// Also render the input as fresh stone and the weathered stone with its
    /// grids from one view: DIR/before.exr, DIR/after.exr and their PNG
    /// previews (`stoneweather render`'s defaults; needs a surface and vdb
    /// in --outputs).
    #[arg(long)]
    render: bool,
    /// Samples per pixel of the --render frames.
    #[arg(long, default_value_t = stoneweather::pipeline::render::defaults::SPP, requires = "render")]
    render_spp: usize,
    /// Width of the --render frames, pixels.
    #[arg(long, default_value_t = stoneweather::pipeline::render::defaults::WIDTH, requires = "render")]
    render_width: usize,
    /// Height of the --render frames, pixels.
    #[arg(long, default_value_t = stoneweather::pipeline::render::defaults::HEIGHT, requires = "render")]
    render_height: usize,
    /// The most memory the run may take, GiB: a job whose estimated peak
    /// (from its voxels) is over it is refused before the cage is built.
    /// Default: the machine's physical memory.
    #[arg(long, value_name = "GIB")]
    max_memory: Option<f64>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

impl WeatherArgs {
    pub fn run(self) -> Result<()> {
        let WeatherArgs {
            mesh,
            output,
            stone,
            environment,
            years,
            rain_dir,
            seed,
            slabs,
            coverage,
            depth,
            resolution,
            normal_resolution,
            intensity,
            gain,
            stepping,
            substeps,
            use_mesh_maps,
            checkpoint,
            checkpoint_every,
            resume,
            voxel_size,
            half,
            outputs,
            target_triangles,
            epochs,
            usdz,
            max_memory,
            render,
            render_spp,
            render_width,
            render_height,
            json,
        } = self;
        use stoneweather::pipeline::outputs::Output;
        if render {
            let surface = [Output::Ply, Output::Obj, Output::Glb]
                .iter()
                .any(|o| outputs.contains(o));
            if !surface || !outputs.contains(&Output::Vdb) {
                bail!("--render renders the weathered surface with its grids: --outputs must include vdb and one of ply, obj, glb");
            }
            use stoneweather::pipeline::render::defaults::{MAX_SIDE, MAX_SPP};
            for (flag, value, max) in [
                ("--render-spp", render_spp, MAX_SPP),
                ("--render-width", render_width, MAX_SIDE),
                ("--render-height", render_height, MAX_SIDE),
            ] {
                if !(1..=max).contains(&value) {
                    bail!("{flag} {value}: expected 1 to {max}");
                }
            }
        }
        let rain_dir = rain_dir.map(|s| parse_vec3(&s)).transpose()?;
        let mut job = stoneweather::pipeline::weather::Job::new(mesh, output);
        job.stone = stone;
        job.environment = environment;
        job.years = years;
        job.rain_dir = rain_dir;
        job.seed = seed;
        job.slabs = slabs;
        job.coverage = coverage;
        job.depth = depth;
        job.resolution = [resolution, normal_resolution.unwrap_or(resolution)];
        job.intensity = intensity;
        job.gains = match gain {
            Some(g) => {
                stoneweather::sim::Gains::parse(&g).map_err(|e| anyhow::anyhow!("--gain {e}"))?
            }
            None => stoneweather::sim::Gains::default(),
        };
        job.stepping = stepping;
        job.substeps = substeps;
        job.use_mesh_maps = use_mesh_maps;
        job.checkpoint = checkpoint;
        job.checkpoint_every = checkpoint_every;
        job.resume = resume;
        job.voxel_size = voxel_size;
        job.half = half;
        job.outputs = outputs;
        job.target_triangles = target_triangles.map(|n| n as usize);
        job.epochs = epochs.unwrap_or(0);
        job.usdz = usdz;
        job.max_memory = max_memory;
        let report = stoneweather::pipeline::weather::run(&job)?;
        if render {
            use stoneweather::pipeline::render;
            let mesh = stoneweather::io::read_mesh(&job.input)?;
            let mut frame = render::Job::new(job.input.clone(), job.output.join("before.exr"));
            frame.spp = render_spp;
            frame.width = render_width;
            frame.height = render_height;
            let frames = render::before_after(&mesh, &job.input, &job.output, &frame)?;
            if !json {
                for f in &frames {
                    eprintln!("{} and {}", f.output.display(), f.preview.display());
                }
            }
        }
        print_summary(&report, json)
    }
}

/// Parses one item of `--outputs`.
fn parse_output(s: &str) -> Result<stoneweather::pipeline::outputs::Output, String> {
    stoneweather::pipeline::outputs::Output::parse(s)
        .ok_or_else(|| format!("{s:?}: expected vdb, usd, glb, obj or ply"))
}

/// Parses `X,Y,Z`.
pub(crate) fn parse_vec3(s: &str) -> Result<glam::DVec3> {
    let v: Vec<f64> = s
        .split(',')
        .map(|c| c.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("--rain-dir {s:?}: expected X,Y,Z, three numbers"))?;
    match v[..] {
        [x, y, z] => Ok(glam::DVec3::new(x, y, z)),
        _ => anyhow::bail!("--rain-dir {s:?}: expected X,Y,Z, three numbers"),
    }
}
