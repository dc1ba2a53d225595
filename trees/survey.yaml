description: >
  Fly to every PoI in order, then RTL or land. Emergencies are checked first
  on every tick; the pre-flight stages run once, so a link that drops and
  comes back never re-uploads or re-arms.
parameters:
  altitude_m: {type: float, doc: take-off and cruise altitude above home}
  hold_s: {type: float, default: 0, doc: hover at each PoI}
  acceptance_radius_m: {type: float, default: 0, doc: "0: the autopilot's own (ArduPilot always uses WPNAV_RADIUS)"}
  photo: {type: bool, default: false, doc: one photo at every PoI}
  end: {type: str, default: rtl, doc: "rtl or land"}
  standby_timeout_s: {type: float, default: 120}
  arm_timeout_s: {type: float, default: 60}
  verify_upload: {type: bool, default: true}
  upload_timeout_s: {type: float, default: 1.5}
  upload_item_timeout_s: {type: float, default: 0.25}
  upload_retries: {type: int, default: 5}
root:
  selector:
    name: Survey
    memory: false
    children:
      - subtree: emergency.yaml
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
                      - WaitStandby: {timeout_s: $standby_timeout_s}
                      - ReadPOIs
                      - BuildMission:
                          altitude_m: $altitude_m
                          hold_s: $hold_s
                          acceptance_radius_m: $acceptance_radius_m
                          photo: $photo
                          end: $end
                      - UploadMission:
                          verify: $verify_upload
                          timeout_s: $upload_timeout_s
                          item_timeout_s: $upload_item_timeout_s
                          retries: $upload_retries
                      - Arm: {timeout_s: $arm_timeout_s}
                      - StartMission
            - MonitorMission
            - WaitLanded
            - Disarm
