description: >
  Fly the PoIs; on the way, once the program watching the drop zone says it is clear (the input
  drop_zone_clear, set through the onboard API), release the payload with a servo; then come home.
  Emergencies first on every tick, as in bt-exec's survey.
inputs:
  drop_zone_clear: {type: bool, doc: "the camera watching the drop zone saw nobody under it"}
parameters:
  altitude_m: {doc: take-off and cruise altitude above home}
  servo: {doc: the servo output of the release}
  pwm: {doc: the PWM that opens it}
root:
  selector:
    name: Delivery
    memory: false
    children:
      - subtree: ../../../trees/emergency.yaml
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
                      - WaitStandby
                      - ReadPOIs
                      - PlanRoute: {altitude_m: $altitude_m}
                      - BuildMission: {altitude_m: $altitude_m}
                      - UploadMission
                      - Arm
                      - StartMission
            - parallel:
                name: Flying
                policy: all
                children:
                  - MonitorMission
                  - oneshot:
                      name: Drop once
                      policy: on_completion
                      child:
                        sequence:
                          name: Drop
                          memory: true
                          children:
                            - WaitForInput: {input: drop_zone_clear, timeout_s: 600}
                            - PayloadRelease: {method: servo, servo: $servo, pwm: $pwm}
            - WaitLanded
            - Disarm
