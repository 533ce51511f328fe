apiVersion: v1
kind: Service
metadata:
  name: prot2prot
spec:
  type: ClusterIP
  ports:
    - name: http
      port: 80
      targetPort: http
