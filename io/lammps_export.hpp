#pragma once
// An ldem network as a LAMMPS data file (read_data, atom_style bond, units si), so that LAMMPS
// can run the same network: bench/lammps_compare.sh times its bond_style harmonic against ldem's
// elastic step.
//
// Atoms: one per node, at its reference position, atom type = one per distinct node mass
// (LAMMPS atom_style bond keeps masses per type).  Bonds: one per intact bar, bond type = one per
// distinct pair (K, r0) with
//   bond_style harmonic:  E = K·(r − r0)²  (LAMMPS puts the ½ into K),  K = EA/(2·L0),  r0 = L0,
// so that the bond's axial stiffness 2K equals the bar's EA/L0 and its rest length is L0.  Numbers
// are written in their shortest exact form: read back, every mass, position, K and r0 is the
// double ldem holds.
//
// Not exported, and counted in the summary: bars that start broken (a notch; they carry no force)
// and mirror bars (a node joined to a symmetry plane, which a LAMMPS bond between two atoms cannot
// be).  Nothing of the bars' softening or fracture is exported: this is the elastic network.
#include <cstddef>
#include <string>

#include "../network/network.hpp"

namespace ldem {

struct LammpsExport {
  std::size_t atoms = 0, atom_types = 0;
  std::size_t bonds = 0, bond_types = 0;
  std::size_t broken_bars = 0;  // left out: broken at the start
  std::size_t mirror_bars = 0;  // left out: node-to-plane springs
};

// A model with more distinct node masses than this is refused (std::invalid_argument): LAMMPS
// allocates its per-type-pair arrays for ntypes², even with pair_style zero.
inline constexpr std::size_t kLammpsMaxAtomTypes = 1000;

// The counts of what write_lammps_data writes (no file).
LammpsExport lammps_counts(const Network& net);
// Writes `path`.  Throws std::invalid_argument for a network LAMMPS cannot hold (too many distinct
// masses), OutputError when the file cannot be written (then no file is left at `path`).
LammpsExport write_lammps_data(const Network& net, const std::string& path,
                               const std::string& title);

}  // namespace ldem
