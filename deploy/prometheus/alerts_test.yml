# Unit tests of alerts.yml: `promtool test rules deploy/prometheus/alerts_test.yml` (tests/deploy
# runs it). Each test has a case that must fire and one that must not, so a broken threshold,
# label set or expression fails here.
rule_files:
  - alerts.yml

evaluation_interval: 1m

tests:
  # staffd down for 3 minutes: fires after the 2 m "for"; the healthy instance does not.
  - interval: 1m
    input_series:
      - series: 'up{job="staffd", instance="ops1:9464"}'
        values: '1 1 0 0 0 0 0'
      - series: 'up{job="staffd", instance="ops2:9464"}'
        values: '1 1 1 1 1 1 1'
    alert_rule_test:
      - eval_time: 3m
        alertname: StaffdTargetDown
        exp_alerts: []
      - eval_time: 5m
        alertname: StaffdTargetDown
        exp_alerts:
          - exp_labels: {severity: page, job: staffd, instance: "ops1:9464"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffdtargetdown"
              summary: "staffd ops1:9464 cannot be scraped"
              description: "Prometheus has failed to scrape ops1:9464 for 2 minutes. Check `systemctl status staffd` (or the pod), `journalctl -u staffd`, and that /healthz answers on the metrics address."
      - eval_time: 5m
        alertname: StaffdTargetMissing
        exp_alerts: []

  # No staffd target at all (only another job's): StaffdTargetMissing after its 5 m.
  - interval: 1m
    input_series:
      - series: 'up{job="node", instance="ops1:9100"}'
        values: '1x10'
    alert_rule_test:
      - eval_time: 3m
        alertname: StaffdTargetMissing
        exp_alerts: []
      - eval_time: 6m
        alertname: StaffdTargetMissing
        exp_alerts:
          - exp_labels: {severity: page, job: staffd}
            exp_annotations:
              runbook_url: "docs/operations.md#staffdtargetmissing"
              summary: "no staffd scrape target"
              description: "Prometheus has no target for job staffd: check the scrape configuration or the pod annotations."

  # SC1's last packet (wall-clock arrival time; the test's clock starts at 0) is at 300 s; SC2 keeps
  # receiving. Only SC1 is stale, once 10 minutes have passed since (plus the 1 m "for").
  - interval: 1m
    input_series:
      - series: 'up{job="staffd", instance="ops1:9464"}'
        values: '1x30'
      - series: 'process_start_time_seconds{job="staffd", instance="ops1:9464"}'
        values: '0x30'
      - series: 'staff_last_packet_timestamp_seconds{job="staffd", instance="ops1:9464", sc="1"}'
        values: '0+60x5 300x25'
      - series: 'staff_last_packet_timestamp_seconds{job="staffd", instance="ops1:9464", sc="2"}'
        values: '0+60x30'
    alert_rule_test:
      - eval_time: 12m
        alertname: StaffInputStale
        exp_alerts: []
      - eval_time: 17m
        alertname: StaffInputStale
        exp_alerts:
          - exp_labels: {severity: page, job: staffd, instance: "ops1:9464", sc: "1"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffinputstale"
              summary: "SC1: no packet accepted for 10 minutes on ops1:9464"
              description: "No packet of spacecraft 1 was accepted for 10 minutes (or none since staffd started 10 minutes ago). Outside a planned pass gap: check the front end feeding the input endpoint, staff_input_peers and staff_packets_rejected_total (packets may arrive but be rejected)."

  # SC3 is configured but has sent nothing since staffd started at 0 (its series is NaN from the
  # start): quiet while the process is younger than 10 minutes, then it fires; SC1 receives.
  - interval: 1m
    input_series:
      - series: 'up{job="staffd", instance="ops1:9464"}'
        values: '1x20'
      - series: 'process_start_time_seconds{job="staffd", instance="ops1:9464"}'
        values: '0x20'
      - series: 'staff_last_packet_timestamp_seconds{job="staffd", instance="ops1:9464", sc="3"}'
        values: 'NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN'
      - series: 'staff_last_packet_timestamp_seconds{job="staffd", instance="ops1:9464", sc="1"}'
        values: '0+60x20'
    alert_rule_test:
      - eval_time: 9m
        alertname: StaffInputStale
        exp_alerts: []
      - eval_time: 13m
        alertname: StaffInputStale
        exp_alerts:
          - exp_labels: {severity: page, job: staffd, instance: "ops1:9464", sc: "3"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffinputstale"
              summary: "SC3: no packet accepted for 10 minutes on ops1:9464"
              description: "No packet of spacecraft 3 was accepted for 10 minutes (or none since staffd started 10 minutes ago). Outside a planned pass gap: check the front end feeding the input endpoint, staff_input_peers and staff_packets_rejected_total (packets may arrive but be rejected)."

  # While the target is down, StaffInputStale stays quiet (StaffdTargetDown speaks).
  - interval: 1m
    input_series:
      - series: 'up{job="staffd", instance="ops1:9464"}'
        values: '0x30'
      - series: 'staff_last_packet_timestamp_seconds{job="staffd", instance="ops1:9464", sc="1"}'
        values: '996840000x30'
    alert_rule_test:
      - eval_time: 20m
        alertname: StaffInputStale
        exp_alerts: []

  # 10 packets/s accepted; CRC rejections at 0.2/s (1.96% of all) fire, APID at 1/min (0.16%) not.
  - interval: 1m
    input_series:
      - series: 'staff_packets_received_total{job="staffd", instance="ops1:9464", sc="1", kind="science"}'
        values: '0+600x30'
      - series: 'staff_packets_rejected_total{job="staffd", instance="ops1:9464", reason="crc"}'
        values: '0+12x30'
      - series: 'staff_packets_rejected_total{job="staffd", instance="ops1:9464", reason="apid"}'
        values: '0+1x30'
    alert_rule_test:
      - eval_time: 8m
        alertname: StaffHighRejectionRate
        exp_alerts: []
      - eval_time: 20m
        alertname: StaffHighRejectionRate
        exp_alerts:
          - exp_labels: {severity: ticket, job: staffd, instance: "ops1:9464", reason: crc}
            exp_annotations:
              runbook_url: "docs/operations.md#staffhighrejectionrate"
              summary: "ops1:9464: 1.958% of packets rejected (crc)"
              description: "Packets are rejected for reason crc (ICD 8). crc or length: a corrupting link; apid: the APID map in the configuration does not match the stream; duplicate: the front end repeats packets."

  # 25 samples/s decoded on SC3 with 0.5 samples/s missing (1.96%): fires once true for 15 m; SC4
  # has none.
  - interval: 1m
    input_series:
      - series: 'staff_samples_decoded_total{job="staffd", instance="ops1:9464", sc="3"}'
        values: '0+1500x40'
      - series: 'staff_missing_samples_total{job="staffd", instance="ops1:9464", sc="3"}'
        values: '0+30x40'
      - series: 'staff_samples_decoded_total{job="staffd", instance="ops1:9464", sc="4"}'
        values: '0+1500x40'
      - series: 'staff_missing_samples_total{job="staffd", instance="ops1:9464", sc="4"}'
        values: '0x40'
    alert_rule_test:
      - eval_time: 10m
        alertname: StaffMissingSamples
        exp_alerts: []
      - eval_time: 35m
        alertname: StaffMissingSamples
        exp_alerts:
          - exp_labels: {severity: ticket, job: staffd, instance: "ops1:9464", sc: "3"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffmissingsamples"
              summary: "SC3: 1.961% of samples missing on ops1:9464"
              description: "The science stream of spacecraft 3 has gaps (staff_missing_samples_total). The GAP events on staff.sc3.event give times and sizes (`staff tap`)."

  # Five drops on one topic at minute 3: fires at once, and is gone once 5 minutes have passed.
  - interval: 1m
    input_series:
      - series: 'staff_publish_dropped_total{job="staffd", instance="ops1:9464", topic="staff.sc1.wf.sr2"}'
        values: '0 0 0 5 5 5 5 5 5 5 5 5'
      - series: 'staff_publish_dropped_total{job="staffd", instance="ops1:9464", topic="staff.status"}'
        values: '0x12'
    alert_rule_test:
      - eval_time: 2m
        alertname: StaffPublishDrops
        exp_alerts: []
      - eval_time: 4m
        alertname: StaffPublishDrops
        exp_alerts:
          - exp_labels: {severity: ticket, job: staffd, instance: "ops1:9464", topic: staff.sc1.wf.sr2}
            exp_annotations:
              runbook_url: "docs/operations.md#staffpublishdrops"
              summary: "ops1:9464: messages dropped on staff.sc1.wf.sr2"
              description: "At least 5 messages of staff.sc1.wf.sr2 were missed by a slow subscriber in 5 minutes. Find it with the subscribers' own sequence-gap reports (`staff tap` prints them); raise output.send_high_water_mark only if it is bursty."
      - eval_time: 10m
        alertname: StaffPublishDrops
        exp_alerts: []

  # ops1: every publication takes about 2 s (p99 above 1 s): fires after 10 m. ops2: under 1 ms.
  - interval: 1m
    input_series:
      - series: 'staff_processing_latency_seconds_bucket{job="staffd", instance="ops1:9464", le="0.001"}'
        values: '0x30'
      - series: 'staff_processing_latency_seconds_bucket{job="staffd", instance="ops1:9464", le="1"}'
        values: '0x30'
      - series: 'staff_processing_latency_seconds_bucket{job="staffd", instance="ops1:9464", le="2.5"}'
        values: '0+120x30'
      - series: 'staff_processing_latency_seconds_bucket{job="staffd", instance="ops1:9464", le="+Inf"}'
        values: '0+120x30'
      - series: 'staff_processing_latency_seconds_bucket{job="staffd", instance="ops2:9464", le="0.001"}'
        values: '0+120x30'
      - series: 'staff_processing_latency_seconds_bucket{job="staffd", instance="ops2:9464", le="1"}'
        values: '0+120x30'
      - series: 'staff_processing_latency_seconds_bucket{job="staffd", instance="ops2:9464", le="2.5"}'
        values: '0+120x30'
      - series: 'staff_processing_latency_seconds_bucket{job="staffd", instance="ops2:9464", le="+Inf"}'
        values: '0+120x30'
    alert_rule_test:
      - eval_time: 8m
        alertname: StaffProcessingLatencyHigh
        exp_alerts: []
      - eval_time: 20m
        alertname: StaffProcessingLatencyHigh
        exp_alerts:
          - exp_labels: {severity: page, job: staffd, instance: "ops1:9464"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffprocessinglatencyhigh"
              summary: "ops1:9464: processing latency p99 2.485s"
              description: "The pipelines fall behind the input. Check staff_queue_depth per spacecraft, CPU (two cores for four spacecraft at HBR), and whether a replay runs at --speed max on the same host."

  # Queue depth 3500 on SC2 for 6 minutes fires; 100 on SC1 does not.
  - interval: 1m
    input_series:
      - series: 'staff_queue_depth{job="staffd", instance="ops1:9464", sc="2"}'
        values: '3500x10'
      - series: 'staff_queue_depth{job="staffd", instance="ops1:9464", sc="1"}'
        values: '100x10'
    alert_rule_test:
      - eval_time: 3m
        alertname: StaffQueueBacklog
        exp_alerts: []
      - eval_time: 6m
        alertname: StaffQueueBacklog
        exp_alerts:
          - exp_labels: {severity: page, job: staffd, instance: "ops1:9464", sc: "2"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffqueuebacklog"
              summary: "SC2: 3500 packets queued on ops1:9464"
              description: "The pipeline of spacecraft 2 falls behind its input; see StaffProcessingLatencyHigh."

  # Issue 19: 40 pipeline_queue_full drops on SC3 at minute 3 page at once; unconfigured-spacecraft
  # ignores do not page (they have their own ticket); nothing at minute 2 or once 5 minutes passed.
  - interval: 1m
    input_series:
      - series: 'staff_packets_dropped_total{job="staffd", instance="ops1:9464", reason="pipeline_queue_full", sc="3"}'
        values: '0 0 0 40 40 40 40 40 40 40 40 40'
      - series: 'staff_packets_dropped_total{job="staffd", instance="ops1:9464", reason="ingest_queue_full", sc="1"}'
        values: '0x12'
      - series: 'staff_packets_dropped_total{job="staffd", instance="ops1:9464", reason="unconfigured_spacecraft", sc="2"}'
        values: '0+10x12'
    alert_rule_test:
      - eval_time: 2m
        alertname: StaffPacketsDropped
        exp_alerts: []
      - eval_time: 4m
        alertname: StaffPacketsDropped
        exp_alerts:
          - exp_labels: {severity: page, job: staffd, instance: "ops1:9464", reason: pipeline_queue_full, sc: "3"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffpacketsdropped"
              summary: "SC3: 40 packets dropped (pipeline_queue_full) on ops1:9464"
              description: "staffd dropped packets because it could not keep up (pipeline_queue_full; sc 0: an APID not in the map). A flood or a burst beyond the calibration's speed: check the senders, CPU, staff_queue_bytes and staff_processing_latency_seconds."
      - eval_time: 10m
        alertname: StaffPacketsDropped
        exp_alerts: []

  # Valid packets of an unconfigured SC2 all along: a ticket once 15 minutes have passed; SC4's
  # ignores stop after minute 3 and never reach the "for".
  - interval: 1m
    input_series:
      - series: 'staff_packets_dropped_total{job="staffd", instance="ops1:9464", reason="unconfigured_spacecraft", sc="2"}'
        values: '0+10x40'
      - series: 'staff_packets_dropped_total{job="staffd", instance="ops1:9464", reason="unconfigured_spacecraft", sc="4"}'
        values: '0 5 10 15x37'
    alert_rule_test:
      - eval_time: 10m
        alertname: StaffUnconfiguredSpacecraft
        exp_alerts: []
      - eval_time: 35m
        alertname: StaffUnconfiguredSpacecraft
        exp_alerts:
          - exp_labels: {severity: ticket, job: staffd, instance: "ops1:9464", sc: "2"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffunconfiguredspacecraft"
              summary: "SC2: valid packets ignored on ops1:9464 (spacecraft not configured)"
              description: "150 valid packets of spacecraft 2 in 15 minutes, which the configuration does not calibrate. Add `spacecraft { id: 2 }` or find the sender."

  # ops1 loses a peer every 20 s (3 a minute) from minute 5: fires 5 minutes after the 10-minute
  # increase passes 10; ops2's one disconnect a minute never does.
  - interval: 1m
    input_series:
      - series: 'staff_input_disconnects_total{job="staffd", instance="ops1:9464"}'
        values: '0x5 3+3x30'
      - series: 'staff_input_disconnects_total{job="staffd", instance="ops2:9464"}'
        values: '0+1x35'
    alert_rule_test:
      - eval_time: 6m
        alertname: StaffInputDisconnects
        exp_alerts: []
      - eval_time: 25m
        alertname: StaffInputDisconnects
        exp_alerts:
          - exp_labels: {severity: ticket, job: staffd, instance: "ops1:9464"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffinputdisconnects"
              summary: "ops1:9464: 30 input disconnects in 10 minutes"
              description: "Senders connect and are lost again. A sender of oversized messages (above inputs.max_message_bytes, the largest ICD packet) is cut by ZeroMQ at each one: check the front end, then the network."

  # ops1 at 230 MiB for 10 minutes fires after its 5 m "for"; ops2 at 100 MiB does not.
  - interval: 1m
    input_series:
      - series: 'process_resident_memory_bytes{job="staffd", instance="ops1:9464"}'
        values: '241172480x12'
      - series: 'process_resident_memory_bytes{job="staffd", instance="ops2:9464"}'
        values: '104857600x12'
    alert_rule_test:
      - eval_time: 3m
        alertname: StaffMemoryHigh
        exp_alerts: []
      - eval_time: 8m
        alertname: StaffMemoryHigh
        exp_alerts:
          - exp_labels: {severity: ticket, job: staffd, instance: "ops1:9464"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffmemoryhigh"
              summary: "ops1:9464: staffd resident memory 230MiB"
              description: "Above the 200 MiB margin below the documented bound of 256 MiB. Check staff_queue_bytes (a flood fills the queues up to their bounds) and whether queues.* or output.* were raised."

  # ops1's journal fails at 2 m (sticky 1): fires at once; ops2's never does.
  - interval: 1m
    input_series:
      - series: 'staff_journal_write_failed{job="staffd", instance="ops1:9464"}'
        values: '0 0 1 1 1 1'
      - series: 'staff_journal_write_failed{job="staffd", instance="ops2:9464"}'
        values: '0x5'
    alert_rule_test:
      - eval_time: 1m
        alertname: StaffJournalWriteFailed
        exp_alerts: []
      - eval_time: 3m
        alertname: StaffJournalWriteFailed
        exp_alerts:
          - exp_labels: {severity: page, job: staffd, instance: "ops1:9464"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffjournalwritefailed"
              summary: "ops1:9464: the input journal cannot be written"
              description: "staffd could not write its input journal (the journal_write_failed log line has the errno). Nothing more is journalled: a crash or restart begins a new run. Free space in journal.directory (journal.retain_segments x journal.segment_bytes) and restart."

  # SC1 with a planted 1.5 % gain error (1 h ratio 0.985) fires once it has lasted an hour; SC2
  # clean (1.0002) never does, nor SC3, 0.985 but over only 100 selected estimates.
  - interval: 1m
    input_series:
      - series: 'staff_xcal_bperp_ratio{job="staffd", instance="ops1:9464", sc="1", window="1h"}'
        values: '0.985x90'
      - series: 'staff_xcal_selected_estimates{job="staffd", instance="ops1:9464", sc="1", window="1h"}'
        values: '3500x90'
      - series: 'staff_xcal_bperp_ratio{job="staffd", instance="ops1:9464", sc="2", window="1h"}'
        values: '1.0002x90'
      - series: 'staff_xcal_selected_estimates{job="staffd", instance="ops1:9464", sc="2", window="1h"}'
        values: '3500x90'
      - series: 'staff_xcal_bperp_ratio{job="staffd", instance="ops1:9464", sc="3", window="1h"}'
        values: '0.985x90'
      - series: 'staff_xcal_selected_estimates{job="staffd", instance="ops1:9464", sc="3", window="1h"}'
        values: '100x90'
    alert_rule_test:
      - eval_time: 50m
        alertname: StaffXcalRatioDrift
        exp_alerts: []
      - eval_time: 65m
        alertname: StaffXcalRatioDrift
        exp_alerts:
          - exp_labels: {severity: ticket, job: staffd, instance: "ops1:9464", sc: "1", window: "1h"}
            exp_annotations:
              runbook_url: "docs/operations.md#staffxcalratiodrift"
              summary: "SC1: STAFF/FGM B_perp ratio 0.9850 for an hour on ops1:9464"
              description: "The 1 h mean of the STAFF / FGM spin-plane DC field ratio of spacecraft 1 has been more than 1 % off 1 for an hour. Check the calibration id in use (staff_calibration_info), the FGM input, and the waveform bands (staff_xcal_band_amplitude_ratio): a drift in both points at STAFF's transfer function, in the DC field only at the spin fit or FGM."
