// Weight initialisation. Orthogonal init (Saxe et al. 2014) is what the PPO implementations
// the paper builds on use (hidden gain sqrt(2), policy head 0.01, value head 1).
#pragma once

#include "common/nn/tensor.h"
#include "common/rng.h"

namespace swarm::nn {

// Fills *w (its current shape) with gain times a random matrix with orthonormal rows or
// columns (whichever is fewer): a QR of a Gaussian matrix, signs fixed by diag(R) so the
// draw is uniform over orthogonal matrices.
void OrthogonalInit(float gain, Rng* rng, Matrix* w);

}  // namespace swarm::nn
