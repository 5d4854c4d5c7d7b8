//! The weathering simulation on meshes made here: calibration against
//! Meierding's marble tombstones, the paper's effects as scenarios, and
//! monotonicity in time. Each check asserts a measured number.
#![allow(clippy::needless_range_loop)]

mod common;

use glam::DVec3;
use std::path::Path;
use stoneweather::pipeline::weather::{prepare, Job, Prepared};
use stoneweather::sim::{Environment, Zone};

/// A vertical marble slab, 0.2 m wide (x), 0.3 m tall (y, up), 0.1 m thick
/// (z), its front face (z = 0.1) toward the rain.
fn tombstone() -> stoneweather::mesh::Mesh {
    common::box_mesh(DVec3::ZERO, DVec3::new(0.2, 0.3, 0.1), [8, 12, 4])
}

fn job(stone: &str, env: Environment, slabs: u32, res: u32) -> Job {
    let mut j = Job::new("<test>".into(), "<none>".into());
    j.stone = stone.into();
    j.environment = env;
    j.slabs = slabs;
    j.resolution = [res, res];
    j.rays = 16;
    j
}

fn prepared(mesh: &stoneweather::mesh::Mesh, job: &Job) -> Prepared {
    prepare(mesh, Path::new("<test>"), job).unwrap()
}

/// Eroded volume (m³) of the voxels whose centres satisfy `inside`.
fn eroded_where(p: &Prepared, inside: impl Fn(DVec3) -> bool) -> f64 {
    let e = p.sim.eroded();
    (0..e.len())
        .filter(|&a| inside(p.sim.lattice.center[a]))
        .map(|a| e[a])
        .sum()
}

/// Mean recession (mm) of the tombstone's upright front face and of its
/// horizontal top, away from their edges, after `years` of `j`.
fn recession(j: &Job, years: f64) -> (f64, f64) {
    let mut p = prepared(&tombstone(), j);
    let steps = p.sim.steps_for(years);
    p.sim.run(steps);
    let (x0, x1) = (0.04, 0.16);
    let (y0, y1) = (0.04, 0.26);
    let front = eroded_where(&p, |c| {
        c.z > 0.07 && (x0..x1).contains(&c.x) && (y0..y1).contains(&c.y)
    });
    let (z0, z1) = (0.02, 0.08);
    let top = eroded_where(&p, |c| {
        c.y > 0.27 && (x0..x1).contains(&c.x) && (z0..z1).contains(&c.z)
    });
    (
        1e3 * front / ((x1 - x0) * (y1 - y0)),
        1e3 * top / ((x1 - x0) * (z1 - z0)),
    )
}

/// Under the default (wind-driven) rain, with the calibrated constants and
/// no rate set by the environment: the upright faces of marble tombstones
/// recede as Meierding (1993) measured, and their horizontal tops faster.
#[test]
fn marble_tombstones_recede_as_meierding_measured() {
    let (rural, rural_top) = recession(&job("marble", Environment::Rural, 24, 6), 100.0);
    let (industrial, industrial_top) =
        recession(&job("marble", Environment::Industrial, 24, 6), 100.0);
    eprintln!(
        "recession in 100 years, upright face (top): rural {rural:.3} mm ({rural_top:.3}), \
         industrial {industrial:.3} mm ({industrial_top:.3})"
    );
    assert!((0.2..=0.8).contains(&rural), "rural {rural} mm");
    assert!(
        (1.5..=4.5).contains(&industrial),
        "industrial {industrial} mm"
    );
    assert!(rural_top > 1.5 * rural && industrial_top > 1.5 * industrial);
}

/// Recession follows from the processes, not from a rate per environment:
/// with dissolution off (k = 0) marble recedes less than half as much, and
/// granite, whose minerals barely dissolve, at least ten times less than
/// marble under the same rain.
#[test]
fn recession_follows_from_dissolution_and_the_stone() {
    let at = |stone: &str, dissolution: f64| {
        let mut j = job(stone, Environment::Industrial, 24, 6);
        j.intensity = 20.0;
        j.gains.dissolution = dissolution;
        recession(&j, 20.0).0
    };
    let (marble, no_dissolution, granite) =
        (at("marble", 1.0), at("marble", 0.0), at("granite", 1.0));
    eprintln!(
        "upright face, 20 years at intensity 20: marble {marble:.3} mm, \
         without dissolution {no_dissolution:.3} mm, granite {granite:.3} mm"
    );
    assert!(
        marble > 0.0 && no_dissolution < 0.5 * marble,
        "{marble} {no_dissolution}"
    );
    assert!(granite < 0.1 * marble, "granite {granite}, marble {marble}");
}

#[test]
fn more_years_erode_more_and_none_erode_nothing() {
    let mut j = job("marble", Environment::Industrial, 24, 6);
    j.intensity = 20.0;
    let mut p = prepared(&tombstone(), &j);
    p.sim.run(0);
    assert_eq!(p.sim.state.eroded_volume, 0.0);
    assert!(p.sim.eroded().iter().all(|&v| v == 0.0));
    p.sim.run(p.sim.steps_for(10.0));
    let ten = p.sim.state.eroded_volume;
    p.sim.run(p.sim.steps_for(40.0));
    let fifty = p.sim.state.eroded_volume;
    eprintln!("eroded: 10 years {ten:.3e} m³, 50 years {fifty:.3e} m³");
    assert!(ten > 0.0 && fifty > 2.0 * ten, "{ten} {fifty}");
}

#[test]
fn a_granite_cube_rounds_off_at_its_edges() {
    let s = 0.2;
    let mesh = common::box_mesh(DVec3::ZERO, DVec3::splat(s), [6, 6, 6]);
    let mut j = job("granite", Environment::Industrial, 54, 6);
    // Sound granite recedes by a few hundredths of a millimetre a century:
    // the intensity brings the corners' rounding into 30 years.
    j.intensity = 300.0;
    j.rain_dir = Some(DVec3::new(0.3, -1.0, 0.2));
    let mut p = prepared(&mesh, &j);
    let steps = p.sim.steps_for(30.0);
    p.sim.run(steps);
    // Distance of a voxel centre to the nearest of the 12 edges, and to the
    // nearest face.
    let edge_dist = |c: DVec3| {
        let d = [c.x.min(s - c.x), c.y.min(s - c.y), c.z.min(s - c.z)];
        let mut e = d;
        e.sort_by(f64::total_cmp);
        (e[0] * e[0] + e[1] * e[1]).sqrt()
    };
    let face_dist = |c: DVec3| c.x.min(s - c.x).min(c.y.min(s - c.y)).min(c.z.min(s - c.z));
    let lat = &p.sim.lattice;
    let e = p.sim.eroded();
    let frac = |pick: &dyn Fn(DVec3) -> bool| {
        let (mut lost, mut had) = (0.0, 0.0);
        for a in 0..lat.len() {
            if pick(lat.center[a]) {
                lost += e[a];
                had += p.sim.medium.density0[a] * lat.volume[a];
            }
        }
        lost / had.max(1e-30)
    };
    let at_edges = frac(&|c| edge_dist(c) < 0.01);
    let on_faces = frac(&|c| face_dist(c) < 0.01 && edge_dist(c) > 0.04);
    eprintln!("fraction of stone lost within 10 mm: edges {at_edges:.3}, faces {on_faces:.3}");
    assert!(
        on_faces > 0.0 && at_edges > 1.5 * on_faces,
        "{at_edges} {on_faces}"
    );
}

/// Index of species `name` in `sim`'s medium.
fn species(sim: &stoneweather::sim::Simulation, name: &str) -> usize {
    sim.medium
        .species
        .iter()
        .position(|s| s.name == name)
        .unwrap()
}

/// Per-area amount (kg/m²) of species `name` in surface crust and solid
/// over the surface voxels where `pick` holds.
fn surface_amount(p: &Prepared, name: &str, crust_only: bool, pick: impl Fn(usize) -> bool) -> f64 {
    let sim = &p.sim;
    let i = species(sim, name);
    let ns = sim.medium.species_count();
    let zones = sim.state.zones(&sim.lattice);
    let (mut m, mut area) = (0.0, 0.0);
    for a in 0..sim.lattice.len() {
        if zones[a] != Zone::Surface || !pick(a) {
            continue;
        }
        let e = sim.lattice.edge[a];
        area += e[0] * e[1];
        m += sim.state.crust[a * ns + i];
        if !crust_only {
            m += sim.state.solid[a * ns + i];
        }
    }
    m / area.max(1e-30)
}

#[test]
fn salts_crust_where_the_exposure_map_deposits_them() {
    let mut j = job("limestone", Environment::Urban, 24, 6);
    j.intensity = 20.0;
    let mut p = prepared(&tombstone(), &j);
    p.sim.params.erosion = false;
    p.sim.run(p.sim.steps_for(5.0));
    let salt = &p.sim.medium.salt;
    let high = surface_amount(&p, "salt", true, |a| salt[a] > 0.5);
    let low = surface_amount(&p, "salt", true, |a| salt[a] < 0.1);
    eprintln!("salt crust: salty {high:.3e} kg/m², elsewhere {low:.3e} kg/m²");
    assert!(high > 0.0 && high > 5.0 * low, "{high} {low}");
}

#[test]
fn sheltered_places_keep_black_carbon() {
    let mut j = job("limestone", Environment::Industrial, 24, 6);
    j.rain_dir = Some(DVec3::new(0.0, -0.5, -0.866));
    let mut p = prepared(&tombstone(), &j);
    p.sim.params.erosion = false;
    p.sim.run(p.sim.steps_for(5.0));
    let wet = &p.sim.medium.wetness;
    let dep = &p.sim.medium.deposit;
    let sheltered = surface_amount(&p, "carbon", true, |a| wet[a] < 0.1 && dep[a] > 0.05);
    let exposed = surface_amount(&p, "carbon", true, |a| wet[a] > 0.6 && dep[a] > 0.05);
    eprintln!("carbon crust: sheltered {sheltered:.3e} kg/m², exposed {exposed:.3e} kg/m²");
    assert!(sheltered > 2.0 * exposed, "{sheltered} {exposed}");
}

/// The paper's Figure 8b: the iron that the water carries out of the
/// iron-rich beds deposits where more water comes and goes. Sulfation is
/// off: the iron traces of the sulfated calcite cement stay in the
/// sheltered crusts instead (the Figure 10 pattern, tested below).
#[test]
fn iron_yellows_the_wet_surface() {
    let mut j = job("sandstone", Environment::Rural, 24, 6);
    j.rain_dir = Some(DVec3::new(0.0, -0.5, -0.866));
    j.gains = stoneweather::sim::Gains::parse("sulfation=0").unwrap();
    let mut p = prepared(&tombstone(), &j);
    p.sim.params.erosion = false;
    p.sim.run(p.sim.steps_for(10.0));
    let wet = &p.sim.medium.wetness;
    let wet_iron = surface_amount(&p, "iron_oxide", true, |a| wet[a] > 0.6);
    let dry_iron = surface_amount(&p, "iron_oxide", true, |a| wet[a] < 0.1);
    eprintln!("iron crust: wet {wet_iron:.3e} kg/m², dry {dry_iron:.3e} kg/m²");
    assert!(
        wet_iron > 2.0 * dry_iron && wet_iron > 0.0,
        "{wet_iron} {dry_iron}"
    );
}

/// The sandstone preset with its phases replaced by two kinds of bed that
/// differ only in porosity and permeability (the same minerals), so that the
/// test sees the effect of porosity alone.
fn two_bed_sandstone(dir: &Path) -> std::path::PathBuf {
    let preset =
        std::fs::read_to_string(common::repo().join("fixtures/stones/sandstone.toml")).unwrap();
    let head = &preset[..preset.find("[[phases]]").expect("the preset has phases")];
    let comp = "{ quartz = 0.84, k_feldspar = 0.06, clay = 0.05, iron_oxide = 0.01, calcite = 0.04, gypsum = 0.0 }";
    let text = format!(
        "{head}[[phases]]\nname = \"sound_bed\"\nshare = 0.5\nporosity = 0.12\npermeability = 1e-13\ncomposition = {comp}\n\n\
         [[phases]]\nname = \"porous_bed\"\nshare = 0.5\nporosity = 0.30\npermeability = 1e-12\ncomposition = {comp}\n"
    );
    let path = dir.join("two-bed-sandstone.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn sandstone_erodes_deeper_in_its_porous_beds() {
    let dir = tempfile::tempdir().unwrap();
    let stone = two_bed_sandstone(dir.path());
    let mut j = job(stone.to_str().unwrap(), Environment::Industrial, 24, 6);
    j.intensity = 8.0;
    j.rain_dir = Some(DVec3::new(0.0, -0.5, -0.866));
    let mut p = prepared(&tombstone(), &j);
    p.sim.run(p.sim.steps_for(20.0));
    let lat = &p.sim.lattice;
    let phi = &p.sim.medium.porosity;
    let e = p.sim.eroded();
    // The front face: eroded fraction of the stone in porous and sound beds.
    let frac = |porous: bool| {
        let (mut lost, mut had) = (0.0, 0.0);
        for a in 0..lat.len() {
            let c = lat.center[a];
            if c.z > 0.08 && (phi[a] > 0.2) == porous {
                lost += e[a];
                had += p.sim.medium.density0[a] * lat.volume[a];
            }
        }
        lost / had.max(1e-30)
    };
    let (porous, sound) = (frac(true), frac(false));
    eprintln!("front 2 cm lost: porous beds {porous:.3}, sound beds {sound:.3}");
    assert!(porous > 1.2 * sound && sound > 0.0, "{porous} {sound}");
}

/// The paper's Figure 9 and the real pattern of black crusts: rain from the
/// front washes it, so the front recedes more while gypsum (sulfation of
/// the calcite) and soot stay on the sheltered back and under the capital.
#[test]
fn a_column_in_the_rain_erodes_its_front_and_crusts_where_sheltered() {
    let label = Path::new("<embedded demo>/column.obj");
    let mesh = stoneweather::io::obj::parse(stoneweather::pipeline::demo::DEMO_OBJ, label).unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    let mid = (lo + hi) * 0.5;
    let mut j = job("limestone", Environment::Industrial, 60, 5);
    j.intensity = 20.0;
    // Rain from the front (+z side), falling toward -z.
    j.rain_dir = Some(DVec3::new(0.0, -0.6, -0.8));
    let mut p = prepared(&mesh, &j);
    p.sim.run(p.sim.steps_for(10.0));
    let mut j = j.clone();
    j.gains = stoneweather::sim::Gains::parse("sulfation=0").unwrap();
    let mut unsulfated = prepared(&mesh, &j);
    unsulfated.sim.run(unsulfated.sim.steps_for(10.0));
    let front = eroded_where(&p, |c| c.z > mid.z);
    let back = eroded_where(&p, |c| c.z < mid.z);
    eprintln!("column eroded: front {front:.3e} m³, back {back:.3e} m³");
    assert!(front > 1.5 * back, "{front} {back}");
    let c = &p.sim.lattice.center;
    let shaft = |a: usize| (0.5..2.1).contains(&c[a].y);
    let radius = |a: usize| c[a].x.hypot(c[a].z);
    let wet = &p.sim.medium.wetness;
    let regions: [(&str, &dyn Fn(usize) -> bool); 3] = [
        ("front", &|a| shaft(a) && c[a].z > 0.1),
        ("back", &|a| shaft(a) && c[a].z < -0.1),
        ("under the capital", &|a| {
            (2.3..2.38).contains(&c[a].y) && radius(a) > 0.26 && wet[a] < 0.05
        }),
    ];
    for name in ["gypsum", "carbon"] {
        let [front, back, under] = regions.map(|(_, pick)| surface_amount(&p, name, true, pick));
        eprintln!(
            "{name} crust: front {front:.3e}, back {back:.3e}, under the capital {under:.3e} kg/m²"
        );
        assert!(
            back > 2.0 * front && under > 2.0 * front,
            "{name}: {front} {back} {under}"
        );
    }
    // The sheltered gypsum is sulfation's: without it, the back keeps only
    // what the water brings out of the stone's own gypsum.
    let [(_, _), (_, back), _] = regions;
    let (with, without) = (
        surface_amount(&p, "gypsum", true, back),
        surface_amount(&unsulfated, "gypsum", true, back),
    );
    eprintln!("gypsum crust on the back: {with:.3e} kg/m², without sulfation {without:.3e}");
    assert!(without < 0.05 * with, "{with} {without}");
}

#[test]
fn weathers_every_shared_mesh() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "chess-rook.usdc",
        "fandisk.obj",
        "spot.obj",
        "stanford-bunny.glb",
        "teapot.obj",
        "utah-teapot.usda",
    ] {
        let out = dir.path().join(name);
        let mut j = Job::new(common::shared_mesh(name), out.clone());
        j.slabs = 30;
        j.resolution = [3, 3];
        j.years = 2.0;
        j.rays = 4;
        j.intensity = 50.0;
        let r = stoneweather::pipeline::weather::run(&j).unwrap();
        assert!(r.voxels > 0 && r.steps == 32, "{name}: {r}");
        for (mineral, err) in &r.mass_balance {
            assert!(*err < 1e-9, "{name}: {mineral} {err}");
        }
        assert!(out.join("weathered.vdb").exists() && out.join("report.json").exists());
    }
}

/// `coverage`: a tombstone's cage of a dozen slabs leaves its sharp edges
/// outside the slabs; asked to cover all of it, the job builds finer cages
/// until one does (or the best), and weathers on the one it kept.
#[test]
fn a_coverage_goal_grows_the_cage_the_job_weathers_on() {
    let mut j = job("marble", Environment::Urban, 12, 3);
    let p = prepared(&tombstone(), &j);
    assert!(p.coverage_tries.is_empty(), "no goal, no tries");
    let short = p.cage_coverage;
    assert!(short < 1.0, "the coarse cage covers everything: {short}");
    j.coverage = Some(1.0);
    let p = prepared(&tombstone(), &j);
    let tries = &p.coverage_tries;
    eprintln!("tombstone tries: {tries:?}");
    assert!(tries.len() >= 2, "{tries:?}");
    assert_eq!(
        tries[0].surface_coverage, short,
        "the first try is the plain cage"
    );
    for w in tries.windows(2) {
        assert!(w[1].slabs > w[0].slabs, "{tries:?}");
    }
    let best = tries.iter().map(|t| t.surface_coverage).fold(0.0, f64::max);
    let kept = tries
        .iter()
        .find(|t| t.surface_coverage >= 1.0)
        .or_else(|| tries.iter().find(|t| t.surface_coverage == best))
        .unwrap();
    assert_eq!(p.cage_coverage, kept.surface_coverage);
    assert_eq!(p.grids.slabs.len(), kept.slabs);
    assert!(p.cage_coverage > short);
    // A goal that is no fraction is refused before anything is built.
    j.coverage = Some(0.0);
    let e = prepare(&tombstone(), Path::new("<test>"), &j)
        .err()
        .expect("a coverage of 0 is refused")
        .to_string();
    assert!(e.contains("--coverage 0"), "{e}");
}

/// The paper's protected top (section 6.2: "achieved by modulating the
/// input wetness map"): the column's wetness painted to 0 above 2.2 m and
/// given through `use_mesh_maps` leaves the top all but uneroded, while the
/// same mesh with its maps computed erodes there; below, the two runs agree.
/// The paper's Figure 9d: black scabs develop on the surface and slowly
/// move inward. On the sheltered surface (wetness under 0.05), the
/// carbon-weighted depth of the crusts below the original surface grows
/// with the years as the gypsum crusts spall and form again on the stone
/// beneath; with erosion off the crusts stay where they formed.
#[test]
fn black_scabs_move_inward_as_the_surface_recedes() {
    let label = Path::new("<embedded demo>/column.obj");
    let mesh = stoneweather::io::obj::parse(stoneweather::pipeline::demo::DEMO_OBJ, label).unwrap();
    let bvh = stoneweather::mesh::Bvh::new(&mesh);
    let mut j = job("limestone", Environment::Industrial, 60, 5);
    j.intensity = 20.0;
    j.rain_dir = Some(DVec3::new(0.0, -0.6, -0.8));
    // The depth of a voxel's surface below the original one: its centre's
    // distance, less half its edge across the layers, plus the edge times
    // the share of its stone gone (the erosion front within the voxel).
    let depth_of_carbon = |p: &Prepared| {
        let sim = &p.sim;
        let (lat, med) = (&sim.lattice, &sim.medium);
        let ns = med.species_count();
        let i = med.species.iter().position(|s| s.name == "carbon").unwrap();
        let eroded = sim.eroded();
        let (mut weighted, mut total) = (0.0, 0.0);
        for a in 0..lat.len() {
            let m = sim.state.crust[a * ns + i];
            if m > 0.0 && med.wetness[a] < 0.05 {
                let h = lat.edge[a][2];
                let gone = eroded[a] / (med.density0[a] * lat.volume[a]).max(1e-30);
                let centre = bvh.closest(lat.center[a]).unwrap().distance;
                weighted += m * (centre - 0.5 * h + gone * h).max(0.0);
                total += m;
            }
        }
        1e3 * weighted / total
    };
    let depths = |erosion: bool| {
        let mut p = prepared(&mesh, &j);
        p.sim.params.erosion = erosion;
        p.sim.run(p.sim.steps_for(5.0));
        let early = depth_of_carbon(&p);
        p.sim.run(p.sim.steps_for(7.0));
        (early, depth_of_carbon(&p))
    };
    let (early, late) = depths(true);
    let (early_still, late_still) = depths(false);
    eprintln!(
        "sheltered carbon-weighted depth: {early:.2} mm at 5 years, {late:.2} mm at 12; \
         without erosion {early_still:.2} and {late_still:.2} mm"
    );
    assert!(late > 2.0 * early, "{early} {late}");
    // Without erosion the crusts keep their place (within 0.05 mm: the
    // carbon's spread over the skin shifts as it accumulates).
    assert!(
        late_still < early_still + 0.05,
        "{early_still} {late_still}"
    );
    assert!(late_still < 0.1 * late, "{late_still} {late}");
}

/// The paper's Figure 10: on a marble statue (the bunny) in polluted air,
/// the yellowing from the iron traces of the calcite stays in the less
/// eroded regions, and the more eroded ones are whiter. Regions are the
/// thirds of the slab columns (patches of the surface) by their recession. The iron
/// comes from the sulfated calcite: without sulfation (the same setup, its
/// gain set to 0) there is none to speak of.
#[test]
fn yellowing_stays_where_the_marble_is_less_eroded() {
    let mesh = stoneweather::io::read_mesh(&common::shared_mesh("stanford-bunny.obj")).unwrap();
    let mut j = job("marble", Environment::Industrial, 60, 6);
    j.intensity = 20.0;
    let fresh = prepared(&mesh, &j).sim;
    let iron_by_erosion = |gains: &str| {
        let mut sim = fresh.clone();
        sim.set_step_gains(stoneweather::sim::Gains::parse(gains).unwrap());
        sim.run(sim.steps_for(20.0));
        let lat = &sim.lattice;
        let ns = sim.medium.species_count();
        let fe = sim
            .medium
            .species
            .iter()
            .position(|s| s.name == "iron_oxide")
            .unwrap();
        let eroded = sim.eroded();
        // Per slab column (the slabs follow the surface, so a column is a
        // patch of it): (recession m, iron crust kg, area m²), over the
        // columns that held stone.
        let layer = (lat.tangential as usize).pow(2);
        let mut columns = vec![(0.0, 0.0, 0.0, 0.0); lat.slabs * layer];
        for a in 0..lat.len() {
            let g = lat.grid_index(a);
            let c = &mut columns[g / lat.per_slab * layer + g % lat.per_slab % layer];
            c.0 += eroded[a];
            c.1 += sim.state.crust[a * ns + fe];
            c.2 = lat.edge[a][0] * lat.edge[a][1];
            c.3 += sim.medium.density0[a];
        }
        let mut voxels: Vec<(f64, f64, f64)> = columns
            .iter()
            .filter(|c| c.3 > 0.0 && c.2 > 0.0)
            .map(|c| (c.0 / c.2, c.1, c.2))
            .collect();
        voxels.sort_by(|x, y| x.0.total_cmp(&y.0));
        let n = voxels.len();
        let third = |t: usize| {
            let part = &voxels[t * n / 3..(t + 1) * n / 3];
            let iron: f64 = part.iter().map(|v| v.1).sum();
            let area: f64 = part.iter().map(|v| v.2).sum();
            let gone = part.iter().map(|v| v.0).sum::<f64>() / part.len() as f64;
            (gone, iron / area)
        };
        [third(0), third(1), third(2)]
    };
    let [least, middle, most] = iron_by_erosion("");
    eprintln!(
        "iron crust by recession: least eroded ({:.2e} m) {:.3e} kg/m², middle ({:.2e} m) {:.3e}, \
         most ({:.2e} m) {:.3e}",
        least.0, least.1, middle.0, middle.1, most.0, most.1
    );
    assert!(
        least.1 > 2.0 * most.1 && least.1 > middle.1,
        "{least:?} {middle:?} {most:?}"
    );
    let [unsulfated, _, _] = iron_by_erosion("sulfation=0");
    eprintln!(
        "without sulfation, least eroded: {:.3e} kg/m²",
        unsulfated.1
    );
    assert!(unsulfated.1 < 1e-3 * least.1, "{unsulfated:?} {least:?}");
}

/// The paper's protected column top ("a protected region with very little
/// wetness ... achieved by modulating the input wetness map"), in rural
/// air: in industrial air SO₂ reaches a dry top as well, and its gypsum
/// crust spalls, as on the sheltered stone of polluted cities.
#[test]
fn a_wetness_map_painted_dry_protects_the_top_of_the_column() {
    let label = Path::new("<embedded demo>/column.obj");
    let mesh = stoneweather::io::obj::parse(stoneweather::pipeline::demo::DEMO_OBJ, label).unwrap();
    let mut j = job("marble", Environment::Rural, 60, 5);
    j.intensity = 200.0;
    let (maps, _) =
        stoneweather::pipeline::exposure::maps_for(&mesh, None, j.rays, false, label).unwrap();
    let cut = 2.2;
    let painted_wetness: Vec<f32> = mesh
        .positions
        .iter()
        .zip(&maps.wetness)
        .map(|(p, &w)| if p.y > cut { 0.0 } else { w })
        .collect();
    let mut painted = mesh.clone();
    painted.attributes.insert("wetness".into(), painted_wetness);
    let run = |use_mesh_maps: bool| {
        let mut j = j.clone();
        j.use_mesh_maps = use_mesh_maps;
        let mut p = prepared(&painted, &j);
        assert_eq!(
            p.map_sources,
            if use_mesh_maps {
                ["mesh", "computed", "computed"]
            } else {
                ["computed"; 3]
            }
        );
        p.sim.run(p.sim.steps_for(10.0));
        (
            eroded_where(&p, |c| c.y > cut + 0.05),
            eroded_where(&p, |c| c.y < cut - 0.3),
        )
    };
    let (top_painted, below_painted) = run(true);
    let (top_computed, below_computed) = run(false);
    eprintln!(
        "eroded top: painted {top_painted:.3e} m³, computed {top_computed:.3e} m³; \
         below: {below_painted:.3e} and {below_computed:.3e} m³"
    );
    assert!(top_computed > 0.0, "{top_computed}");
    assert!(
        top_painted < 0.05 * top_computed,
        "{top_painted} {top_computed}"
    );
    assert!(
        (below_painted - below_computed).abs() < 0.2 * below_computed,
        "{below_painted} {below_computed}"
    );
}

/// A gain scales its own process and no other: salt at gain 2 doubles the
/// salt the exposure map brings into the stone and leaves the soot alone;
/// erosion at gain 0 stops the granular events and dissolution at gain 0
/// the rain film's, so that with both nothing is removed.
#[test]
fn a_gain_scales_its_own_process_alone() {
    let mut j = job("limestone", Environment::Industrial, 24, 6);
    j.intensity = 20.0;
    let crusts = |gains: &str| {
        let mut j = j.clone();
        j.gains = stoneweather::sim::Gains::parse(gains).unwrap();
        let mut p = prepared(&tombstone(), &j);
        p.sim.params.erosion = false;
        p.sim.run(p.sim.steps_for(5.0));
        let totals = p.sim.totals();
        let brought = |name: &str| {
            let i = p.sim.medium.species.iter().position(|s| s.name == name);
            totals[i.unwrap()].brought()
        };
        (brought("salt"), brought("carbon"))
    };
    let (salt1, carbon1) = crusts("");
    let (salt2, carbon2) = crusts("salt=2");
    eprintln!("salt {salt1:.3e} -> {salt2:.3e} kg, carbon {carbon1:.3e} -> {carbon2:.3e} kg");
    assert!(
        salt1 > 0.0 && (salt2 / salt1 - 2.0).abs() < 0.01,
        "{salt1} {salt2}"
    );
    assert!(
        carbon1 > 0.0 && (carbon2 / carbon1 - 1.0).abs() < 0.01,
        "{carbon1} {carbon2}"
    );
    let eroded = |gains: &str| {
        let mut j = j.clone();
        j.gains = stoneweather::sim::Gains::parse(gains).unwrap();
        let mut p = prepared(&tombstone(), &j);
        p.sim.run(p.sim.steps_for(10.0));
        eroded_where(&p, |_| true)
    };
    // Erosion's gain scales the granular events; the rain film's
    // dissolution and sulfation go on, and stop only with their own gains.
    let (on, grains_off, off) = (
        eroded(""),
        eroded("erosion=0"),
        eroded("erosion=0,dissolution=0,sulfation=0"),
    );
    eprintln!(
        "eroded: default {on:.3e} m³, erosion=0 {grains_off:.3e} m³, \
         and dissolution=0,sulfation=0 {off:.3e} m³"
    );
    assert!(
        on > grains_off && grains_off > 0.0 && off == 0.0,
        "{on} {grains_off} {off}"
    );
}

/// Resolution: the same cage (the demo column's, 30 slabs) at `--resolution`
/// 8, 16 and 32 gives the same recession and crusts per m² of its surface
/// within 15 %: limestone in industrial air at intensity 20 for 3 years,
/// where the gypsum crust, the soot and the iron of the sulfated calcite
/// form and the runoff and spalling take them. The crust is a layer at the
/// surface whatever the voxels' thickness: SO₂ reaches the calcite beneath
/// a spent surface voxel and the stone recedes from the surface inward.
#[test]
fn recession_and_crusts_per_square_metre_hold_from_resolution_8_to_32() {
    let label = Path::new("<embedded demo>/column.obj");
    let mesh = stoneweather::io::obj::parse(stoneweather::pipeline::demo::DEMO_OBJ, label).unwrap();
    let area = mesh.surface_area();
    let per_m2 = |res: u32| -> [f64; 4] {
        let mut j = job("limestone", Environment::Industrial, 30, res);
        j.intensity = 20.0;
        let mut p = prepare(&mesh, label, &j).unwrap();
        p.sim.run(p.sim.steps_for(3.0));
        let sim = &p.sim;
        let ns = sim.medium.species_count();
        let crust = |name: &str| -> f64 {
            let i = species(sim, name);
            sim.state.crust.iter().skip(i).step_by(ns).sum::<f64>() / area
        };
        [
            sim.eroded().iter().sum::<f64>() / area,
            crust("gypsum"),
            crust("carbon"),
            crust("iron_oxide"),
        ]
    };
    let runs: Vec<(u32, [f64; 4])> = [8, 16, 32].into_iter().map(|r| (r, per_m2(r))).collect();
    for (r, v) in &runs {
        eprintln!(
            "resolution {r}: recession {:.4e} m, gypsum {:.4e}, carbon {:.4e}, iron {:.4e} kg/m²",
            v[0], v[1], v[2], v[3]
        );
    }
    let names = ["recession", "gypsum", "carbon", "iron"];
    for (x, (rx, vx)) in runs.iter().enumerate() {
        for (ry, vy) in &runs[x + 1..] {
            for k in 0..4 {
                assert!(vx[k] > 0.0, "{} at {rx}", names[k]);
                let change = vy[k] / vx[k] - 1.0;
                assert!(
                    change.abs() < 0.15,
                    "{} from resolution {rx} to {ry}: {:+.1} %",
                    names[k],
                    100.0 * change
                );
            }
        }
    }
}
