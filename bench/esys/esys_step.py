"""Times ESyS-Particle on the specimen of bench/esys (run under mpirun, see README.md).

  mpirun -np 3 esysparticle esys_step.py GEO STEPS DT rot|nrot [WARMUP]

GEO: the LSMGeometry file written by `particle_step_bench make` (particles and the bond list, the
same bonds ldem uses).  2 workers (mpiDimList [2,1,1]) + the master.  rot: RotSphere particles,
BrittleBeamPrms rotational beam bonds (normal, shear, bending, twist), FrictionPrms between
unbonded touching particles (excluded on bonded pairs); nrot: NRotSphere particles, NRotBondPrms
central bonds, NRotElasticPrms between unbonded particles.  Both: rigid walls at y = 0 (fixed)
and at the top (moving down at 0.05 m/s) with NRotElasticWallPrms, no damping.  Bond strengths
are set so that nothing breaks.  Prints one line "key=value ...".
"""
import os
import sys
import time

from esys.lsm import (BrittleBeamPrms, FrictionPrms, LsmMpi, NRotBondPrms, NRotElasticPrms,
                      NRotElasticWallPrms)
from esys.lsm.util import BoundingBox, Vec3

geo, steps, dt, kind = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
warmup = int(sys.argv[5]) if len(sys.argv) > 5 else 5

# The specimen's extent and counts from the geometry file's header and sections.
with open(geo) as f:
    lines = f.read().split("\n")
box = [float(v) for v in lines[1].split()[1:7]]
first_particle = lines.index("Simple") + 2
n_particles = int(lines[first_particle - 1])
centres = [tuple(map(float, lines[k].split()[:3]))
           for k in range(first_particle, first_particle + n_particles)]
first_bond = lines.index("BeginConnect") + 2
n_bonds = int(lines[first_bond - 1])
longest_bond = 0.0
for k in range(first_bond, first_bond + n_bonds):
    i, j = (int(v) for v in lines[k].split()[:2])
    d = sum((a - b) ** 2 for a, b in zip(centres[i], centres[j])) ** 0.5
    longest_bond = max(longest_bond, d)
side = box[4]

young, poisson, density = 30e9, 0.25, 2500.0
r_max = 1e-3
# Linear spring of about the ldem bonds' mean axial stiffness E·π·r_b²/L (r_b ≈ L/2 ≈ 0.6 mm).
k_normal = young * 3.14159 * 0.6e-3

sim = LsmMpi(numWorkerProcesses=2, mpiDimList=[2, 1, 1])
# The grid must exceed the longest bond (bonds up to 2 R_max + T·R_min with the bonding
# tolerance T) and 2 R_max plus the Verlet distance (ESyS-Particle tutorial, "initNeighbourSearch":
# gridSpacing > 2 maxRadius + verletDist, about 2.5 maxRadius).  The Verlet distance is ldem's
# default neighbour-list skin, R_min/2 (the tutorial suggests about 0.2 R_min).
r_min = 0.25e-3
verlet = 0.5 * r_min
sim.initNeighbourSearch(particleType="RotSphere" if kind == "rot" else "NRotSphere",
                        gridSpacing=max(2.5 * r_max, 1.05 * longest_bond + verlet),
                        verletDist=verlet)
sim.setTimeStepSize(dt)
sim.setNumTimeSteps(steps + warmup)
margin = 2.0 * r_max
sim.setSpatialDomain(BoundingBox(Vec3(-margin, -margin, -margin),
                                 Vec3(side + margin, side + margin, side + margin)))
t_setup = time.perf_counter()
sim.readGeometry(geo)
print(f"# readGeometry {time.perf_counter() - t_setup:.2f} s", flush=True)
sim.setParticleDensity(tag=0, mask=-1, Density=density)
if kind == "rot":
    sim.createInteractionGroup(BrittleBeamPrms(name="bonds", youngsModulus=young,
                                               poissonsRatio=poisson, cohesion=1e12,
                                               tanAngle=1.0, tag=0))
    sim.createInteractionGroup(FrictionPrms(name="friction", youngsModulus=young,
                                            poissonsRatio=poisson, dynamicMu=0.5,
                                            staticMu=0.5))
    sim.createExclusion(interactionName1="bonds", interactionName2="friction")
else:
    sim.createInteractionGroup(NRotBondPrms(name="bonds", normalK=k_normal, breakDistance=1.0,
                                            tag=0, scaling=False))
    sim.createInteractionGroup(NRotElasticPrms(name="elastic", normalK=k_normal, scaling=False))
    sim.createExclusion(interactionName1="bonds", interactionName2="elastic")
sim.createWall(name="bottom", posn=Vec3(0.0, 0.0, 0.0), normal=Vec3(0.0, 1.0, 0.0))
sim.createWall(name="top", posn=Vec3(0.0, side, 0.0), normal=Vec3(0.0, -1.0, 0.0))
for wall in ("bottom", "top"):
    sim.createInteractionGroup(NRotElasticWallPrms(name=wall + "_repel", wallName=wall,
                                                   normalK=k_normal))
# The top wall moves down at 0.05 m/s: moved by v·dt before each step (setVelocityOfWall hangs
# the first step in ESyS-Particle 2.3.5 here).
wall_step = Vec3(0.0, -0.05 * dt, 0.0)
print("# set up", flush=True)

t_warm = time.perf_counter()
for _ in range(warmup):
    sim.moveWallBy("top", wall_step)
    sim.runTimeStep()
print(f"# {warmup} warm-up steps {time.perf_counter() - t_warm:.2f} s", flush=True)


def machine_jiffies():
    """(busy, total) jiffies of all cores from /proc/stat: how busy the machine was, whoever ran."""
    with open("/proc/stat") as stat:
        v = [int(x) for x in stat.readline().split()[1:]]
    idle = v[3] + v[4]  # idle + iowait
    return sum(v) - idle, sum(v)


busy0, total0 = machine_jiffies()
c0 = time.process_time()
t0 = time.perf_counter()
for _ in range(steps):
    sim.moveWallBy("top", wall_step)
    sim.runTimeStep()
wall = time.perf_counter() - t0
cpu = time.process_time() - c0
busy1, total1 = machine_jiffies()
busy_cores = (busy1 - busy0) / max(total1 - total0, 1) * os.cpu_count()
print(f"code=esys_{kind} particles={sim.getNumParticles()} bonds_in_file={n_bonds} workers=2 "
      f"steps={steps} dt={dt:.6g} wall_s={wall:.4f} step_ms={1e3 * wall / steps:.4f} "
      f"bond_updates_per_s={n_bonds * steps / wall:.4g} "
      f"master_cpu_per_wall={cpu / wall:.2f} machine_busy_cores={busy_cores:.2f} "
      f"top_wall_force_y={sim.getWallForce('top')[1]:.6g}", flush=True)
sim.exit()
