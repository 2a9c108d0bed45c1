/* Pair styles rgran/hooke/history and rgran/hertz/history: see pair_rgran.h. */
#include "pair_rgran.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_neigh_history.h"
#include "force.h"
#include "neigh_list.h"
#include "update.h"
#include "utils.h"

#include "granular.h"

#include <cmath>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;

PairRGran::PairRGran(LAMMPS *lmp, int normal) :
    PairGranHookeHistory(lmp), normal_model(normal), law(nullptr), book_ledger(1), batch_entry(0),
    pending(0)
{
  // Our history: the spring xi (3 doubles, antisymmetric in i, j) and its force scale (1,
  // symmetric). Set before init_style creates fix neigh/history with size_history values.
  size_history = 4;
  nondefault_history_transfer = 1;
  nextra = LEDGER_CHANNELS;
  pvector = new double[nextra];
  for (int m = 0; m < nextra; m++) pvector[m] = 0.0;
}

PairRGran::~PairRGran()
{
  granular_law_free(law);
  delete[] pvector;
}

void PairRGran::fail(int status)
{
  char message[512];
  granular_last_error(message, sizeof(message));
  error->one(FLERR, std::string("granular (status ") + std::to_string(status) + "): " + message);
}

void PairRGran::make_law()
{
  granular_law_free(law);
  law = nullptr;
  int status = granular_law_new(normal_model, kn, kt, gamman, gammat, xmu, limit_damping, &law);
  if (status != GRANULAR_OK) {
    char message[512];
    granular_last_error(message, sizeof(message));
    error->all(FLERR, std::string("Illegal pair_style rgran parameters: ") + message);
  }
  if (granular_law_history_doubles(law) != (size_t) size_history)
    error->all(FLERR, "granular law needs a history size the pair style does not hold");
}

// gran/hertz/history's arguments, then optionally `ledger yes|no` and `entry native|batch`, in
// either order.
void PairRGran::settings(int narg, char **arg)
{
  book_ledger = 1;
  batch_entry = 0;
  while (narg >= 2) {
    const std::string key = arg[narg - 2], value = arg[narg - 1];
    if (key == "ledger") {
      if (value == "yes")
        book_ledger = 1;
      else if (value == "no")
        book_ledger = 0;
      else
        error->all(FLERR, "Illegal pair_style rgran ledger value " + value + " (yes or no)");
    } else if (key == "entry") {
      if (value == "native")
        batch_entry = 0;
      else if (value == "batch")
        batch_entry = 1;
      else
        error->all(FLERR,
                   "Illegal pair_style rgran entry value " + value + " (native or batch)");
    } else {
      break;
    }
    narg -= 2;
  }
  PairGranHookeHistory::settings(narg, arg);
  make_law();
}

void PairRGran::write_restart_settings(FILE *fp)
{
  PairGranHookeHistory::write_restart_settings(fp);
  fwrite(&book_ledger, sizeof(int), 1, fp);
}

void PairRGran::read_restart_settings(FILE *fp)
{
  PairGranHookeHistory::read_restart_settings(fp);
  if (comm->me == 0) utils::sfread(FLERR, &book_ledger, sizeof(int), 1, fp, nullptr, error);
  MPI_Bcast(&book_ledger, 1, MPI_INT, 0, world);
  make_law();
}

void PairRGran::init_style()
{
  PairGranHookeHistory::init_style();
  if (fix_rigid) error->all(FLERR, "Pair style rgran does not support rigid bodies");
}

// Spring antisymmetric, scale symmetric when the pair is stored as j-i.
void PairRGran::transfer_history(double *source, double *target)
{
  target[0] = -source[0];
  target[1] = -source[1];
  target[2] = -source[2];
  target[3] = source[3];
}

static void fill(granular_body &b, const double *x, const double *v, const double *omega,
                 double radius, double mass)
{
  for (int k = 0; k < 3; k++) {
    b.position[k] = x[k];
    b.velocity[k] = v[k];
    b.angular_velocity[k] = omega[k];
  }
  b.radius = radius;
  b.mass = mass;
}

// Contacts handed to granular per call.
static const size_t BATCH = 256;

void PairRGran::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  // The setup pass advances no time: the held springs are not advanced (shearupdate = 0 in
  // gran/hooke/history), which the C ABI does for dt = 0.
  const double step = update->setupflag ? 0.0 : dt;
  // Per-atom energies or virials are tallied contact by contact, on the batch entry.
  if (batch_entry || eflag_atom || vflag_atom || cvflag_atom)
    compute_batches(step);
  else
    compute_native(step);
}

// One call of granular_lammps_compute on LAMMPS's arrays: it walks the list, tests the pairs,
// evaluates the contacts and adds their forces in place; only the sums come back.
void PairRGran::compute_native(double step)
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  granular_atoms atoms;
  atoms.nlocal = nlocal;
  atoms.nall = nall;
  atoms.x = nall ? atom->x[0] : nullptr;
  atoms.v = nall ? atom->v[0] : nullptr;
  atoms.omega = nall ? atom->omega[0] : nullptr;
  atoms.radius = atom->radius;
  atoms.rmass = atom->rmass;
  atoms.mask = atom->mask;
  atoms.freeze_bit = freeze_group_bit;
  atoms.f = nall ? atom->f[0] : nullptr;
  atoms.torque = nall ? atom->torque[0] : nullptr;

  granular_neighbours neighbours;
  neighbours.inum = list->inum;
  neighbours.ilist = list->ilist;
  neighbours.numneigh = list->numneigh;
  neighbours.firstneigh = list->firstneigh;
  neighbours.neighmask = NEIGHMASK;
  neighbours.firsttouch = fix_history->firstflag;
  neighbours.firstvalue = fix_history->firstvalue;

  granular_sums sums;
  const int status = granular_lammps_compute(law, &atoms, &neighbours, step, force->newton_pair,
                                             book_ledger, vflag_global, &sums);
  if (status != GRANULAR_OK) fail(status);

  double ledger[LEDGER_CHANNELS] = {0.0};
  ledger[LEDGER_NORMAL_VISCOUS] = sums.normal_viscous;
  ledger[LEDGER_TANGENTIAL_VISCOUS] = sums.tangential_viscous;
  ledger[LEDGER_COULOMB_SLIDING] = sums.coulomb_sliding;
  ledger[LEDGER_HISTORY_PROJECTION] = sums.history_projection;
  ledger[LEDGER_HISTORY_DISCARDED] = sums.history_discarded;
  ledger[LEDGER_STIFFNESS_WORK] = sums.stiffness_change;
  ledger[LEDGER_ELASTIC] = sums.elastic;
  ledger[LEDGER_SLIDING] = sums.sliding;
  ledger[LEDGER_CONTACTS] = sums.contacts;
  add_ledger(ledger);
  if (eflag_global) eng_vdwl += sums.elastic;
  if (vflag_global)
    for (int k = 0; k < 6; k++) virial[k] += sums.virial[k];
}

// This pass's channels into pvector: energies summed, the elastic energy and the contacts as
// they are now.
void PairRGran::add_ledger(const double *ledger)
{
  for (int m = LEDGER_NORMAL_VISCOUS; m <= LEDGER_STIFFNESS_WORK; m++) pvector[m] += ledger[m];
  pvector[LEDGER_DISSIPATION] += ledger[LEDGER_NORMAL_VISCOUS] +
      ledger[LEDGER_TANGENTIAL_VISCOUS] + ledger[LEDGER_COULOMB_SLIDING] +
      ledger[LEDGER_HISTORY_PROJECTION] + ledger[LEDGER_HISTORY_DISCARDED] -
      ledger[LEDGER_STIFFNESS_WORK];
  pvector[LEDGER_ELASTIC] = ledger[LEDGER_ELASTIC];
  pvector[LEDGER_SLIDING] += ledger[LEDGER_SLIDING];
  pvector[LEDGER_CONTACTS] = ledger[LEDGER_CONTACTS];
}

// The contacts gathered into batches of granular_contacts_evaluate, their forces added and
// tallied here one by one (per-atom energies and virials need that).
void PairRGran::compute_batches(double step)
{
  double **x = atom->x;
  double **v = atom->v;
  double **omega = atom->omega;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;

  const int inum = list->inum;
  int *ilist = list->ilist;
  int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = fix_history->firstflag;
  double **firsthistory = fix_history->firstvalue;

  double ledger[LEDGER_CHANNELS] = {0.0};
  granular_body bi;
  batch_i.resize(BATCH);
  batch_j.resize(BATCH);
  batch_history.resize(BATCH);
  batch_pairs.resize(BATCH);
  batch_out.resize(BATCH);
  pending = 0;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double mass_i = (mask[i] & freeze_group_bit) ? INFINITY : rmass[i];
    fill(bi, x[i], v[i], omega[i], radius[i], mass_i);
    int *touch = firsttouch[i];
    double *allhistory = firsthistory[i];
    int *jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double *history = &allhistory[size_history * jj];
      const double delx = x[i][0] - x[j][0];
      const double dely = x[i][1] - x[j][1];
      const double delz = x[i][2] - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radsum = radius[i] + radius[j];

      if (rsq >= radsum * radsum) {
        // A contact that opened releases the energy of the spring it discards (booked from
        // the batch's outcome); its history is zeroed either way.
        const bool release = touch[jj] && book_ledger;
        touch[jj] = 0;
        if (!release) {
          for (int m = 0; m < size_history; m++) history[m] = 0.0;
          continue;
        }
      } else {
        touch[jj] = 1;
      }
      const double mass_j = (mask[j] & freeze_group_bit) ? INFINITY : rmass[j];
      batch_i[pending] = bi;
      fill(batch_j[pending], x[j], v[j], omega[j], radius[j], mass_j);
      batch_history[pending] = history;
      // A pair across ranks with newton off is computed on both: half its energy on each.
      const double weight = (newton_pair || j < nlocal) ? 1.0 : 0.5;
      BatchPair &pair = batch_pairs[pending];
      pair.i = i;
      pair.j = j;
      pair.weight = weight;
      pair.del[0] = delx;
      pair.del[1] = dely;
      pair.del[2] = delz;
      if (++pending == BATCH) flush(step, ledger, evflag);
    }
  }
  flush(step, ledger, evflag);
  add_ledger(ledger);
}

// Evaluate the gathered batch and add its forces, torques and ledger in pair order.
void PairRGran::flush(double step, double *ledger, int tally)
{
  const size_t n = pending;
  if (n == 0) return;
  const int status = granular_contacts_evaluate(law, n, batch_i.data(), batch_j.data(), step,
                                                batch_history.data(), book_ledger,
                                                batch_out.data());
  if (status != GRANULAR_OK) fail(status);

  double **f = atom->f;
  double **torque = atom->torque;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  for (size_t k = 0; k < n; k++) {
    const BatchPair &p = batch_pairs[k];
    const granular_outcome &out = batch_out[k];
    const int i = p.i, j = p.j;
    if (!out.in_contact) {
      ledger[LEDGER_HISTORY_DISCARDED] += p.weight * out.released;
      continue;
    }
    ledger[LEDGER_CONTACTS] += p.weight;
    f[i][0] += out.force[0];
    f[i][1] += out.force[1];
    f[i][2] += out.force[2];
    torque[i][0] += out.torque_i[0];
    torque[i][1] += out.torque_i[1];
    torque[i][2] += out.torque_i[2];
    if (newton_pair || j < nlocal) {
      f[j][0] -= out.force[0];
      f[j][1] -= out.force[1];
      f[j][2] -= out.force[2];
      torque[j][0] += out.torque_j[0];
      torque[j][1] += out.torque_j[1];
      torque[j][2] += out.torque_j[2];
    }

    const granular_ledger &l = out.ledger;
    ledger[LEDGER_NORMAL_VISCOUS] += p.weight * l.normal_viscous_power * step;
    ledger[LEDGER_TANGENTIAL_VISCOUS] += p.weight * l.tangential_viscous_power * step;
    ledger[LEDGER_COULOMB_SLIDING] += p.weight * l.coulomb_sliding;
    ledger[LEDGER_HISTORY_PROJECTION] += p.weight * l.history_projection;
    ledger[LEDGER_STIFFNESS_WORK] += p.weight * l.stiffness_change;
    ledger[LEDGER_SLIDING] += p.weight * l.sliding_power * step;
    const double elastic = l.normal_elastic + l.tangential_elastic;
    ledger[LEDGER_ELASTIC] += p.weight * elastic;

    if (tally)
      ev_tally_xyz(i, j, nlocal, newton_pair, elastic, 0.0, out.force[0], out.force[1],
                   out.force[2], p.del[0], p.del[1], p.del[2]);
  }
  pending = 0;
}

// For compute pair/local: the force of the held history without changing it (as
// gran/hooke/history's single): fforce = normal force / r, svector[0..2] the tangential force,
// svector[3] its magnitude.
double PairRGran::single(int i, int j, int, int, double rsq, double, double, double &fforce)
{
  for (int m = 0; m < single_extra; m++) svector[m] = 0.0;
  fforce = 0.0;
  double *radius = atom->radius;
  const double radsum = radius[i] + radius[j];
  if (rsq >= radsum * radsum) return 0.0;

  int jnum = list->numneigh[i];
  int *jlist = list->firstneigh[i];
  double held[4] = {0.0, 0.0, 0.0, 0.0};
  for (int jj = 0; jj < jnum; jj++) {
    if ((jlist[jj] & NEIGHMASK) == j) {
      memcpy(held, &fix_history->firstvalue[i][size_history * jj], sizeof(held));
      break;
    }
  }

  double **x = atom->x;
  int *mask = atom->mask;
  granular_body bi, bj;
  fill(bi, x[i], atom->v[i], atom->omega[i], radius[i],
       (mask[i] & freeze_group_bit) ? INFINITY : atom->rmass[i]);
  fill(bj, x[j], atom->v[j], atom->omega[j], radius[j],
       (mask[j] & freeze_group_bit) ? INFINITY : atom->rmass[j]);
  granular_outcome out;
  const int status = granular_contact_evaluate(law, &bi, &bj, 0.0, held, &out);
  if (status != GRANULAR_OK) fail(status);

  const double r = sqrt(rsq);
  const double del[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
  fforce = out.normal_force / r;
  double magnitude = 0.0;
  for (int k = 0; k < 3; k++) {
    svector[k] = out.force[k] - fforce * del[k];
    magnitude += svector[k] * svector[k];
  }
  svector[3] = sqrt(magnitude);
  return 0.0;
}
