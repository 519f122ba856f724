/* Bare-metal harness for the MPC's real-time iteration (wmr_gym.export.c_mpc) on an emulated Cortex-M3.
   benchmarks/mcu_cost.py writes mpc_inputs.h (a plan, parameters and duals the Python MPC met mid-episode) and
   counts the instructions between the markers: first a loop of known length (the count's own check), then one
   wmr_mpc_step, then a second one from the plan the first returned (the next period's warm start, unshifted). */
#include <stdint.h>
#include "board.h"
#include "mpc_inputs.h"

int wmr_mpc_step(const float *plan, const float *params, const float *duals, float *plan_out, float *duals_out);

int main(void)
{
    static float plan[WMR_MPC_N], duals[WMR_MPC_N], plan_out[WMR_MPC_N], duals_out[WMR_MPC_N];
    int i, status;
    for (i = 0; i < WMR_MPC_N; ++i) {
        plan[i] = WMR_MPC_PLAN[i];
        duals[i] = WMR_MPC_DUALS[i];
    }
    wmr_mark_begin();
    spin(1000);
    wmr_mark_end();
    wmr_mark_begin();
    status = wmr_mpc_step(plan, WMR_MPC_PARAMS, duals, plan_out, duals_out);
    wmr_mark_end();
    wmr_mark_begin();
    status += wmr_mpc_step(plan_out, WMR_MPC_PARAMS, duals_out, plan, duals);
    wmr_mark_end();
    sink = plan[0] + (float)status;
    semihost(0x18, (void *)0x20026); /* SYS_EXIT, ADP_Stopped_ApplicationExit: QEMU exits with status 0 */
    return 0;
}
