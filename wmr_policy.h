/* wmr_policy.h: the smc controller of wmr-gym (python -m wmr_gym.export). C99, float32. */
#ifndef WMR_POLICY_H
#define WMR_POLICY_H

#define WMR_OBS_DIM 5
#define WMR_POLICY_SMC 1

/* What the firmware keeps between control periods (zero it with wmr_controller_reset). */
typedef struct {
    float pi_integral[2];   /* (right, left), rev: the PI loops (29) */
    float last_action[2];   /* the previous action in [-1, 1] */
    float error_integral[2];/* integrals of x_e and y_e, m s */
    int started;            /* 0 until the first step of an episode */
} wmr_state;

/* The policy: one observation in the env's layout (WMR_OBS_DIM floats) to the action in
   [-1, 1]^2. */
void wmr_policy_act(const float *obs, float *action);
/* One control period: pose estimate (x, y, theta), reference (x_r, y_r, theta_r, v_r, w_r), measured wheel
   speeds (right, left; rad/s) to the motor voltages (right, left; V). */
void wmr_controller_step(wmr_state *s, const float pose[3], const float ref[5], const float wheel_speeds[2],
                         float voltages[2]);
void wmr_controller_reset(wmr_state *s);

#endif
