description: >
  Plan a short route over the PoIs and check the battery can fly it, then
  fly to every PoI (taking the onboard API's changes meanwhile: PoIs added
  or skipped, pause, resume, abort), then RTL or land. PoIs added or skipped
  before take-off are taken on the ground (ChangeOnGround). Emergencies are checked first
  on every tick; the pre-flight stages run once, so a link that drops and
  comes back never re-uploads or re-arms. Parameters say no type or default:
  they take those of the ports (or subtree parameters) they feed.
parameters:
  altitude_m: {doc: take-off and cruise altitude above home}
  route: {doc: "best (shortest), nearest or as-given"}
  cruise_speed_mps: {doc: horizontal speed for the flight estimate}
  endurance_min: {doc: flight time on a full pack}
  battery_reserve_pct: {doc: charge that must be left on landing}
  hold_s: {doc: hover at each PoI}
  acceptance_radius_m: {doc: "0: the autopilot's own (ArduPilot always uses WPNAV_RADIUS)"}
  photo: {doc: one photo at every PoI}
  end: {doc: "rtl or land"}
  standby_timeout_s: {doc: give up waiting for the autopilot to be ready}
  arm_timeout_s: {doc: give up arming}
  verify_upload: {doc: read the mission back and compare}
  upload_timeout_s: {doc: mission protocol timeout for the first answer and the final ack}
  upload_item_timeout_s: {doc: mission protocol timeout per item}
  upload_retries: {doc: mission protocol resends}
  link_lost_exit_s: {doc: end the run (exit 3) when the link is lost this long}
  allowed_modes: {doc: modes the autopilot may enter by itself}
  battery_critical_pct: {doc: land below this remaining charge}
  battery_critical_v: {doc: land below this voltage}
  battery_low_pct: {doc: return below this remaining charge}
  battery_low_v: {doc: return below this voltage}
  battery_debounce_s: {doc: how long a low voltage must last}
  max_distance_m: {doc: geofence radius from home}
  max_altitude_m: {doc: geofence ceiling above home}
  replan: {doc: "on_new_poi: PoIs added or skipped in flight (the onboard API) plan the rest again; off"}
  max_added_pois: {doc: PoIs that may be added in one flight}
  return_altitude_m: {doc: "the autopilot's RTL altitude above home, set before arming; 0: its own (a fleet: the layer)"}
  transit_layer: {doc: "every leg at altitude_m, down to a PoI's own altitude only over it (a fleet: true)"}
root:
  selector:
    name: Survey
    memory: false
    children:
      - subtree:
          file: emergency.yaml
          parameters:
            link_lost_exit_s: $link_lost_exit_s
            allowed_modes: $allowed_modes
            battery_critical_pct: $battery_critical_pct
            battery_critical_v: $battery_critical_v
            battery_low_pct: $battery_low_pct
            battery_low_v: $battery_low_v
            battery_debounce_s: $battery_debounce_s
            max_distance_m: $max_distance_m
            max_altitude_m: $max_altitude_m
      - sequence:
          name: Mission
          memory: true
          children:
            - oneshot:
                name: Once
                child:
                  sequence:
                    name: Preflight
                    memory: true
                    children:
                      # PoIs added or skipped through the onboard API while the autopilot gets ready join
                      # the mission's own, before its route is planned.
                      - parallel:
                          name: Standing by
                          policy: one
                          children:
                            - WaitStandby: {timeout_s: $standby_timeout_s}
                            - ChangeOnGround:
                                method: $route
                                end: $end
                                altitude_m: $altitude_m
                                hold_s: $hold_s
                                cruise_speed_mps: $cruise_speed_mps
                                endurance_min: $endurance_min
                                battery_reserve_pct: $battery_reserve_pct
                                max_distance_m: $max_distance_m
                                transit_layer: $transit_layer
                                replan: $replan
                                max_added_pois: $max_added_pois
                                verify: $verify_upload
                                timeout_s: $upload_timeout_s
                                item_timeout_s: $upload_item_timeout_s
                                retries: $upload_retries
                      - ReadPOIs
                      - PlanRoute:
                          method: $route
                          end: $end
                          altitude_m: $altitude_m
                          hold_s: $hold_s
                          cruise_speed_mps: $cruise_speed_mps
                          endurance_min: $endurance_min
                          battery_reserve_pct: $battery_reserve_pct
                          max_distance_m: $max_distance_m
                          transit_layer: $transit_layer
                      - BuildMission:
                          altitude_m: $altitude_m
                          hold_s: $hold_s
                          acceptance_radius_m: $acceptance_radius_m
                          photo: $photo
                          end: $end
                          transit_layer: $transit_layer
                      - UploadMission:
                          verify: $verify_upload
                          timeout_s: $upload_timeout_s
                          item_timeout_s: $upload_item_timeout_s
                          retries: $upload_retries
                      - UploadFence:
                          timeout_s: $upload_timeout_s
                          item_timeout_s: $upload_item_timeout_s
                          retries: $upload_retries
                      - EnableFence
                      - SetReturnAltitude:
                          altitude_m: $return_altitude_m
                      # Those asked for since standing by (planning, uploading) waited for this stage: planned
                      # again and uploaded again before the arming.
                      - ChangeOnGround:
                          name: Last changes
                          waits: false
                          method: $route
                          end: $end
                          altitude_m: $altitude_m
                          hold_s: $hold_s
                          cruise_speed_mps: $cruise_speed_mps
                          endurance_min: $endurance_min
                          battery_reserve_pct: $battery_reserve_pct
                          max_distance_m: $max_distance_m
                          transit_layer: $transit_layer
                          replan: $replan
                          max_added_pois: $max_added_pois
                          verify: $verify_upload
                          timeout_s: $upload_timeout_s
                          item_timeout_s: $upload_item_timeout_s
                          retries: $upload_retries
                      - Arm: {timeout_s: $arm_timeout_s}
                      - StartMission
            # ChangeMission takes the onboard API's requests until the vehicle is down: after the last PoI, on
            # the way home or down, an abort (RTL or LAND) is still taken.
            - parallel:
                name: Flying
                policy: one
                children:
                  - sequence:
                      name: To the ground
                      memory: true
                      children:
                        - MonitorMission
                        - EndMission: {end: $end}
                        - WaitLanded
                  - ChangeMission:
                      replan: $replan
                      max_added_pois: $max_added_pois
                      battery_low_pct: $battery_low_pct
                      verify: $verify_upload
                      timeout_s: $upload_timeout_s
                      item_timeout_s: $upload_item_timeout_s
                      retries: $upload_retries
            # After an abort through the API (ChangeMission's SUCCESS): down under RTL or LAND.
            - WaitLanded: {name: Landed}
            - Disarm
