#include <dstmd/kernels/recording/contact_observables.hpp>

namespace dstmd {

void ContactSums::add(const ContactSums& o) {
  sn_xx += o.sn_xx;
  sn_xy += o.sn_xy;
  sn_yx += o.sn_yx;
  sn_yy += o.sn_yy;
  st_xx += o.st_xx;
  st_xy += o.st_xy;
  st_yx += o.st_yx;
  st_yy += o.st_yy;
  injected += o.injected;
  elastic_normal += o.elastic_normal;
  elastic_tangential += o.elastic_tangential;
  spring_change += o.spring_change;
  discarded += o.discarded;
  contacts += o.contacts;
}

void PowerRecords::reserve_more(std::size_t more) {
  const std::size_t needed = size + more + kPadElements;
  if (needed <= capacity()) return;
  const std::size_t grown = needed + needed / 8;  // headroom, as reserve_with_headroom
  pair.resize(grown);
  for (aligned_vector<double>* v : {&nx, &ny, &normal_damping, &ftx, &fty, &damp_tx, &damp_ty})
    v->resize(grown);
}

}  // namespace dstmd
