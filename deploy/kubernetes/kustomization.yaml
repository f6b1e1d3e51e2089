# kubectl apply -k deploy/kubernetes   (docs/deployment.md). The ConfigMaps are generated from the
# files under config/ with a content hash in their names, so a configuration change rolls the pods.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: staff-sc
resources:
  - namespace.yaml
  - staffd.yaml
  - reprocess-job.yaml
configMapGenerator:
  - {name: staffd-sc1, files: [staffd.textproto=config/staffd-sc1.textproto]}
  - {name: staffd-sc2, files: [staffd.textproto=config/staffd-sc2.textproto]}
  - {name: staffd-sc3, files: [staffd.textproto=config/staffd-sc3.textproto]}
  - {name: staffd-sc4, files: [staffd.textproto=config/staffd-sc4.textproto]}
  - {name: staff-reprocess, files: [staffd.textproto=config/staff-reprocess.textproto]}
