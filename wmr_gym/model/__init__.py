"""The robot without Gymnasium or pymunk: parameters (Table 2), kinematics (7)-(14), DC motors and PI loops
(28)-(29), sensors, disturbances, references, and the argument checks every layer uses."""
