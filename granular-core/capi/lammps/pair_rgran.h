/* granular's contact laws inside LAMMPS: pair styles rgran/hooke/history and
 * rgran/hertz/history, computed through the granular C ABI (include/granular.h).
 *
 * They take the arguments of gran/hooke/history and gran/hertz/history and reuse their
 * machinery (fix neigh/history for the contact history, neighbour requests, cutoffs, restarts,
 * freeze groups) by deriving from PairGranHookeHistory; only the force loop is ours. The energy
 * ledger is accumulated per rank in pvector and read in an input with
 *   compute ledger all pair rgran/hertz/history
 * (c_ledger[1..10], summed over ranks; see LEDGER_* below). The stored elastic energy of the
 * contacts is also tallied as the pair energy, so thermo's pe is it.
 *
 * A last keyword pair `ledger no` (after gran/hertz/history's own arguments) computes forces
 * only, as gran/hertz/history does: no ledger channel is booked (c_ledger[1..9] stay 0, the
 * pair energy too; c_ledger[10] still counts the contacts). `ledger yes` is the default.
 *
 * A force pass is one call of granular_lammps_compute on LAMMPS's own arrays and neighbour
 * list: granular walks the rows, tests the pairs as gran/hertz/history does, and adds the forces
 * in place, in pair order. A pass that tallies per-atom energies or virials (compute
 * stress/atom, pe/atom) gathers the contacts into batches of granular_contacts_evaluate instead
 * (the contacts in overlap several at a time in SIMD lanes with `ledger no`) and tallies them one
 * by one; `entry batch` (after the other arguments, before or after `ledger`) makes every pass do
 * so. Both give each contact the same bits. */
#ifndef LMP_PAIR_RGRAN_H
#define LMP_PAIR_RGRAN_H

#include "pair_gran_hooke_history.h"

#include <vector>

#include "granular.h"

namespace LAMMPS_NS {

class PairRGran : public PairGranHookeHistory {
 public:
  // Channels of pvector, energies summed since the style was defined.
  enum {
    LEDGER_NORMAL_VISCOUS,      // 1: normal dashpot losses
    LEDGER_TANGENTIAL_VISCOUS,  // 2: tangential dashpot losses
    LEDGER_COULOMB_SLIDING,     // 3: Coulomb sliding losses
    LEDGER_HISTORY_PROJECTION,  // 4: spring energy removed by keeping it in the tangent plane
    LEDGER_HISTORY_DISCARDED,   // 5: spring energy of contacts that opened
    LEDGER_STIFFNESS_WORK,      // 6: work of the Hertz scaling of the held spring (a source)
    LEDGER_DISSIPATION,         // 7: net loss, 1 + 2 + 3 + 4 + 5 - 6
    LEDGER_ELASTIC,             // 8: elastic energy stored in the contacts now
    LEDGER_SLIDING,             // 9: Eq. 8's sliding: -F_t . v_t dt of contacts at the Coulomb
                                //    limit (a part of 7, not added to it)
    LEDGER_CONTACTS,            // 10: contacts in overlap now (counted with `ledger no` too)
    LEDGER_CHANNELS
  };

  PairRGran(class LAMMPS *, int normal_model);
  ~PairRGran() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void init_style() override;
  void read_restart_settings(FILE *) override;
  void write_restart_settings(FILE *) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void transfer_history(double *, double *) override;

 private:
  int normal_model;
  granular_law *law;
  int book_ledger;
  int batch_entry;    // `entry batch`: every pass through granular_contacts_evaluate
  void make_law();
  void compute_native(double step);
  void compute_batches(double step);
  void add_ledger(const double *ledger);
  void fail(int status);

  // The batch being gathered: bodies, history slots and what the scatter needs of each pair.
  struct BatchPair {
    int i, j;
    double weight;
    double del[3];
  };
  std::vector<granular_body> batch_i, batch_j;
  std::vector<double *> batch_history;
  std::vector<granular_outcome> batch_out;
  std::vector<BatchPair> batch_pairs;
  size_t pending;    // contacts gathered in the batch so far
  void flush(double step, double *ledger, int eflag_or_vflag);
};

}    // namespace LAMMPS_NS

#endif
