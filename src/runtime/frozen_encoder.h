// limits.encoder_frozen_*: a joint whose reading has stayed on one count for longer than
// encoder_frozen_s while the D/A held a voltage that, by the model, moves it.
//
// encoder_frozen_u_V is many times the Coulomb friction (47), all that holds this horizontal
// arm at rest (g = 0 in (48)): held for encoder_frozen_s it moves a joint by many counts.
//  - While the reference moves at speed (Approaching, Running) the count must follow it, and
//    the present |u| is judged: a controller facing a frozen reading swings its command through
//    zero, and a continuous-|u| rule would restart its clock at every crossing (0.36-0.40 s to
//    detect instead of 0.10-0.25 s, measured).
//  - While the reference comes to rest (Stopping) and rests (Holding) a joint may stay on one
//    count for longer than encoder_frozen_s as it should: only a sustained command, |the mean
//    u| over the still stretch, says it should have moved (a controller winding up against a
//    frozen reading drives one way). The other joint's count flips put spikes of either sign
//    on a still joint's command, which move it by no count: no frozen encoder. Measured with
//    the inverse-dynamics controller (its Euler velocity (56) turns each flip into a one-period
//    spike): in a hold outside its in-position window, spikes up to 2.7 V, mean |u| 0.65 V but
//    mean u 0.036 V over 0.15 s; at a stop's end with late wake-ups, joint 2 on one count for
//    150 ms under spikes of 1.5 V. Inside the hold's window the feedback rests at 0 V; a frozen
//    encoder there goes unseen until a command asks for motion (nothing is driven, and the arm
//    is where the reading says as long as nothing pushes it).
#pragma once

#include <array>
#include <cstdint>

#include "config/config.h"

namespace armctl {

class FrozenEncoderWatch {
 public:
  // Every joint starts a new stretch (a run begins, a fault is cleared).
  void restart() noexcept { still_ = {false, false}; }

  struct Reading {
    Vec2 q = Vec2::Zero();  // this reading [rad], at period k
    std::uint64_t k = 0;
    Vec2 prev_q = Vec2::Zero();  // the one before [rad], at period prev_k
    std::uint64_t prev_k = 0;
    bool have_prev = false;
    Vec2 held_u = Vec2::Zero();  // what the D/A held between them [V]
    bool settling = false;       // the reference comes to rest or rests (Stopping, Holding)
  };
  // True if a joint's encoder is frozen.
  [[nodiscard]] bool frozen(const Reading& r, const LimitsConfig& l, double period_s) noexcept;

 private:
  std::array<bool, 2> still_{};
  std::array<std::uint64_t, 2> since_{};  // the period of the stretch's first reading
  std::array<std::uint64_t, 2> ticks_{};  // readings in the stretch since
  std::array<double, 2> u_sum_{};         // the sum of their held u [V]
};

}  // namespace armctl
