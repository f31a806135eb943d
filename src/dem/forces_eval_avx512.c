/* The contact law over a batch, AVX-512 version, chosen by CMake; contract in
 * forces_internal.h. The loop of forces_eval_body.h, which GCC vectorises here with AVX-512 gathers; kept
 * out of line (inlined into the scatter loop, GCC 12 no longer vectorises it). */
#include "forces_eval_body.h"

__attribute__((noinline)) void sf_forces_eval(const sf_sim *sim, const sf_pairtab *pt, sf_cbatch *b) {
  if (pt->uniform)
    sf_forces_eval_body(sim, pt, b, 1);
  else
    sf_forces_eval_body(sim, pt, b, 0);
}

__attribute__((noinline)) void sf_forces_eval_mixed(const sf_sim *sim, const sf_pairtab *pt, sf_cbatch *b) {
  if (pt->uniform)
    sf_forces_eval_body_f(sim, pt, b, 1);
  else
    sf_forces_eval_body_f(sim, pt, b, 0);
}

__attribute__((noinline)) void sf_forces_eval_walls(const sf_sim *sim, const sf_spring *hist, sf_wbatch *b) {
  sf_forces_eval_walls_body(sim, hist, b);
}
