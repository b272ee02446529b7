//! ROS 2 services the way rclpy and rclcpp on Fast DDS (Jazzy's default RMW) do them:
//! the Enhanced RPC-over-DDS mapping (request id in the inline QoS, no payload
//! header), DDS topics `rq/<name>Request` and `rr/<name>Reply`, and reliable, volatile,
//! keep-last-10 QoS (`rmw_qos_profile_services_default`). Service names resolve like
//! topic names (`~/reset`, namespaces, `-r` remaps).
//!
//! A server can be awaited or polled: a fixed-rate loop (the simulator's control step)
//! takes pending requests without blocking. A client call never waits longer than its
//! caller allows.

use crate::node::RosNode;
use crate::{RuntimeError, qos};
use auv_msgs::RosMessage;
pub use auv_msgs::std_srvs::RosService;
use ros2_client::{Name, QosProfile, RmwRequestId, ServiceMapping, ServiceTypeName};
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// An auv_msgs type as ros2-client's `Message`: neither that trait nor our message
/// types belong to this crate, so a transparent newtype carries the impl. Serde
/// transparency keeps the CDR bytes those of the message itself.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(transparent)]
struct Wire<M>(M);

impl<M: RosMessage> ros2_client::Message for Wire<M> {}

/// `rmw_qos_profile_services_default`, so rclpy clients and servers match ours.
fn service_qos() -> QosProfile {
    qos::reliable(10)
}

/// Identifies one request to its server, so the response reaches the right client.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RequestId(RmwRequestId);

impl RosNode {
    /// A server for service `name` (relative names are in the node's namespace, `~/`
    /// names under the node). Poll it with [`ServiceServer::try_next_request`] or
    /// [`ServiceServer::serve_pending`], or await [`ServiceServer::next_request`].
    pub fn service_server<S: RosService>(
        &mut self,
        name: &str,
    ) -> Result<ServiceServer<S>, RuntimeError> {
        let (service, ros_name, type_name) = self.service_names::<S>(name)?;
        let inner = self
            .ros_node_mut()
            .create_server::<Wire<S::Request>, Wire<S::Response>>(
                ServiceMapping::Enhanced,
                &ros_name,
                &type_name,
                service_qos(),
                service_qos(),
            )
            .map_err(|e| service_error(&service, "creating the server", e))?;
        log::debug!("serving {service} ({})", S::TYPE_NAME);
        Ok(ServiceServer { inner, service })
    }

    /// A client of service `name`, resolved as for [`RosNode::service_server`].
    pub fn service_client<S: RosService>(
        &mut self,
        name: &str,
    ) -> Result<ServiceClient<S>, RuntimeError> {
        let (service, ros_name, type_name) = self.service_names::<S>(name)?;
        let inner = self
            .ros_node_mut()
            .create_client::<Wire<S::Request>, Wire<S::Response>>(
                ServiceMapping::Enhanced,
                &ros_name,
                &type_name,
                service_qos(),
                service_qos(),
            )
            .map_err(|e| service_error(&service, "creating the client", e))?;
        Ok(ServiceClient { inner, service })
    }

    /// The resolved service name, its ros2-client form, and the service type name
    /// (checked against the request and response names, which rclpy's must equal).
    fn service_names<S: RosService>(
        &self,
        name: &str,
    ) -> Result<(String, Name, ServiceTypeName), RuntimeError> {
        let service = self.resolve_topic(name)?;
        let ros_name =
            Name::parse(&service).map_err(|e| service_error(&service, "parsing the name", e))?;
        let t = S::type_name();
        let consistent = t.namespace == "srv"
            && S::Request::TYPE_NAME == format!("{}_Request", S::TYPE_NAME)
            && S::Response::TYPE_NAME == format!("{}_Response", S::TYPE_NAME);
        if !consistent {
            return Err(RuntimeError::Service {
                service,
                action: "checking the type",
                reason: format!(
                    "{} must pair {0}_Request with {0}_Response, not {} with {}",
                    S::TYPE_NAME,
                    S::Request::TYPE_NAME,
                    S::Response::TYPE_NAME
                ),
            });
        }
        Ok((service, ros_name, ServiceTypeName::new(t.package, t.name)))
    }
}

fn service_error(service: &str, action: &'static str, e: impl std::fmt::Display) -> RuntimeError {
    RuntimeError::Service {
        service: service.to_owned(),
        action,
        reason: e.to_string(),
    }
}

/// Server end of a service, bound to its resolved name.
pub struct ServiceServer<S: RosService> {
    inner: ros2_client::Server<Wire<S::Request>, Wire<S::Response>>,
    service: String,
}

impl<S: RosService> ServiceServer<S> {
    /// The next waiting request, without blocking. A request that does not decode is
    /// an error naming the service (it is dropped; the server stays usable).
    pub fn try_next_request(&self) -> Result<Option<(RequestId, S::Request)>, RuntimeError> {
        self.inner
            .receive_request()
            .map(|o| o.map(|(id, Wire(req))| (RequestId(id), req)))
            .map_err(|e| service_error(&self.service, "taking a request", e))
    }

    /// The next request, waiting for one. Cancel-safe: dropping the future before it
    /// completes loses no request.
    pub async fn next_request(&self) -> Result<(RequestId, S::Request), RuntimeError> {
        self.inner
            .async_receive_request()
            .await
            .map(|(id, Wire(req))| (RequestId(id), req))
            .map_err(|e| service_error(&self.service, "taking a request", e))
    }

    /// Sends the response to request `id`. It is queued, not yet delivered: keep the
    /// server alive through [`RosNode::shutdown`]'s linger, since dropping the server
    /// drops its writer and with it any response not yet sent.
    pub fn respond(&self, id: RequestId, response: S::Response) -> Result<(), RuntimeError> {
        self.inner
            .send_response(id.0, Wire(response))
            .map_err(|e| service_error(&self.service, "sending the response", e))
    }

    /// Answers every request waiting now with `handler`, without blocking; returns
    /// how many. Meant for a loop that checks once per step (a reset between steps).
    pub fn serve_pending(
        &self,
        mut handler: impl FnMut(S::Request) -> S::Response,
    ) -> Result<usize, RuntimeError> {
        let mut served = 0;
        while let Some((id, request)) = self.try_next_request()? {
            self.respond(id, handler(request))?;
            served += 1;
        }
        Ok(served)
    }

    /// Waits for one request and answers it with `handler`.
    pub async fn serve_one(
        &self,
        handler: impl FnOnce(S::Request) -> S::Response,
    ) -> Result<(), RuntimeError> {
        let (id, request) = self.next_request().await?;
        self.respond(id, handler(request))
    }

    /// The resolved service name, e.g. `/girona500/girona_sim/reset`.
    pub fn service(&self) -> &str {
        &self.service
    }
}

/// Client end of a service, bound to its resolved name.
pub struct ServiceClient<S: RosService> {
    inner: ros2_client::Client<Wire<S::Request>, Wire<S::Response>>,
    service: String,
}

impl<S: RosService> ServiceClient<S> {
    /// Waits until a server's request reader and response writer have matched ours,
    /// or fails after `timeout`. Call this first: requests are volatile, so one sent
    /// before a server matched is lost and its call times out (as in rclpy).
    pub async fn wait_for_service(
        &self,
        node: &RosNode,
        timeout: Duration,
    ) -> Result<(), RuntimeError> {
        let matched = std::pin::pin!(self.inner.wait_for_service(node.ros_node()));
        match futures::future::select(matched, smol::Timer::after(timeout)).await {
            futures::future::Either::Left(_) => Ok(()),
            futures::future::Either::Right(_) => Err(RuntimeError::ServiceUnavailable {
                service: self.service.clone(),
                waited: timeout,
            }),
        }
    }

    /// Sends `request` and waits up to `timeout` for its response. Takes `&mut self`
    /// because concurrent calls on one client would consume each other's responses;
    /// a late response to a timed-out call is recognised and skipped by the next one.
    pub async fn call(
        &mut self,
        request: S::Request,
        timeout: Duration,
    ) -> Result<S::Response, RuntimeError> {
        let call = async {
            let id = self
                .inner
                .async_send_request(Wire(request))
                .await
                .map_err(|e| service_error(&self.service, "sending the request", e))?;
            self.inner
                .async_receive_response(id)
                .await
                .map(|Wire(response)| response)
                .map_err(|e| service_error(&self.service, "receiving the response", e))
        };
        let call = std::pin::pin!(call);
        match futures::future::select(call, smol::Timer::after(timeout)).await {
            futures::future::Either::Left((result, _)) => result,
            futures::future::Either::Right(_) => Err(RuntimeError::ServiceTimeout {
                service: self.service.clone(),
                timeout,
            }),
        }
    }

    /// The resolved service name.
    pub fn service(&self) -> &str {
        &self.service
    }
}
