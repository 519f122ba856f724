/* Bare-metal harness for the exported controllers on an emulated Cortex-M3 (QEMU's lm3s6965evb board).
   benchmarks/mcu_cost.py runs it under QEMU with one instruction per translation block and an execution trace,
   and counts the instructions executed between a wmr_mark_begin() and the next wmr_mark_end(): first a loop of
   known length (the count's own check), then one wmr_policy_act, then wmr_controller_step at eight headings. */
#include <stdint.h>
#include "wmr_policy.h"
#include "board.h"

int main(void)
{
    float obs[WMR_OBS_DIM], action[2], volts[2];
    /* the reference sample, and the velocities ahead for an agent that observes them (0.5 s and 1 s ahead, then
       0.2 s ahead, the last two of WMR_REF_DIM): on the circle, the same v_r and w_r at every lead */
    const float pose[3] = {-0.2f, -0.3f, 0.0f};
    const float ref[WMR_REF_DIM] = {0.0f, 0.0f, 0.785398f, 0.25f, 0.5f
#if WMR_REF_DIM > 5
        , 0.25f, 0.5f
#endif
#if WMR_REF_DIM > 7
        , 0.25f, 0.5f
#endif
#if WMR_REF_DIM > 9
        , 0.25f, 0.5f
#endif
    };
    const float speeds[2] = {3.0f, 2.5f};
    wmr_state state;
    int i;
    for (i = 0; i < WMR_OBS_DIM; ++i) obs[i] = 0.05f * (float)(i + 1);
    obs[3] = 0.25f;
    obs[4] = 0.5f;
    wmr_controller_reset(&state);
    wmr_controller_step(&state, pose, ref, speeds, volts); /* the first step of an episode integrates nothing */
    wmr_mark_begin();
    spin(1000);
    wmr_mark_end();
    wmr_mark_begin();
    wmr_policy_act(obs, action);
    wmr_mark_end();
    for (i = 0; i < 8; ++i) { /* the step at eight headings around the circle: the trigonometry's cost varies */
        float turned[3] = {pose[0], pose[1], -3.0f + 0.8f * (float)i};
        wmr_mark_begin();
        wmr_controller_step(&state, turned, ref, speeds, volts);
        wmr_mark_end();
    }
    wmr_mark_begin(); /* straight-line code: mcu_cost.py checks the trace's count against objdump's listing */
    wmr_controller_reset(&state);
    wmr_mark_end();
    sink = action[0] + volts[0];
    semihost(0x18, (void *)0x20026); /* SYS_EXIT, ADP_Stopped_ApplicationExit: QEMU exits with status 0 */
    return 0;
}
