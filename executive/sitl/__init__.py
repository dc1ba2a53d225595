"""Real autopilots as software in the loop: ArduCopter SITL and PX4 SITL (SIH) as processes, one or several side by
side, and what a ground station on their second port can make them do (faults, a battery run low)."""
