// deploy/tether/tether.xml (filled with the test bench's addresses) loads in Fast DDS and says what the tether
// needs (docs/architecture.md section 4): UDPv4 only, 4 MiB buffers, 1400-byte messages,
// unicast-only discovery with initial peers, 50 ms heartbeat on reliable writers.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <cstdint>
#include <set>
#include <sstream>
#include <string>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/attributes/PublisherAttributes.h>
#include <fastrtps/attributes/SubscriberAttributes.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include "../support/test_support.hpp"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::LocatorList_t;
using eprosima::fastrtps::xmlparser::XMLP_ret;
using eprosima::fastrtps::xmlparser::XMLProfileManager;

namespace {

std::string profilesPath() { return UNDERTOW_TEST_TETHER_FILE; }

std::set<std::string> addresses(const LocatorList_t& list) {
  std::set<std::string> out;
  for (const auto& loc : list) out.insert(IPLocator::toIPv4string(loc));
  return out;
}

class TetherProfiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ASSERT_EQ(fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(profilesPath()),
              ReturnCode_t::RETCODE_OK)
        << profilesPath();
  }
};

void checkParticipant(const std::string& profile, const std::string& own, const std::string& other,
                      std::uint32_t max_message = 1400) {
  fdds::DomainParticipantQos qos;
  ASSERT_EQ(fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(profile, qos),
            ReturnCode_t::RETCODE_OK)
      << profile;
  EXPECT_FALSE(qos.transport().use_builtin_transports) << profile;
  ASSERT_EQ(qos.transport().user_transports.size(), 1u) << profile;
  const auto udp =
      std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(qos.transport().user_transports[0]);
  ASSERT_TRUE(udp) << profile << ": the transport is not UDPv4";
  EXPECT_EQ(udp->sendBufferSize, 4u << 20);
  EXPECT_EQ(udp->receiveBufferSize, 4u << 20);
  EXPECT_EQ(udp->maxMessageSize, max_message) << profile;
  EXPECT_GE(udp->maxInitialPeersRange, 8u);
  EXPECT_EQ(udp->interfaceWhiteList, std::vector<std::string>{own});
  const auto& builtin = qos.wire_protocol().builtin;
  EXPECT_EQ(addresses(builtin.metatrafficUnicastLocatorList), std::set<std::string>{own}) << profile;
  EXPECT_TRUE(builtin.metatrafficMulticastLocatorList.empty()) << profile;
  EXPECT_EQ(addresses(builtin.initialPeersList), (std::set<std::string>{own, other})) << profile;
  EXPECT_EQ(addresses(qos.wire_protocol().default_unicast_locator_list), std::set<std::string>{own}) << profile;
  EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty()) << profile;
}

}  // namespace

TEST_F(TetherProfiles, VehicleParticipantIsUnicastUdpOnTheTether) {
  checkParticipant("tether_vehicle", "10.213.0.1", "10.213.0.2");
}

TEST_F(TetherProfiles, TopsideParticipantIsUnicastUdpOnTheTether) {
  checkParticipant("tether_topside", "10.213.0.2", "10.213.0.1");
}

// The secure variants: the same, with room for the DDS-Security handshake.
TEST_F(TetherProfiles, SecureParticipantsCarryTheSecurityHandshake) {
  checkParticipant("tether_secure_vehicle", "10.213.0.1", "10.213.0.2", 8192);
  checkParticipant("tether_secure_topside", "10.213.0.2", "10.213.0.1", 8192);
}

TEST_F(TetherProfiles, ReliableWriterHeartbeatsEvery50ms) {
  eprosima::fastrtps::PublisherAttributes writer;
  ASSERT_EQ(XMLProfileManager::fillPublisherAttributes("tether_reliable_writer", writer, false), XMLP_ret::XML_OK);
  EXPECT_EQ(writer.qos.m_reliability.kind, eprosima::fastrtps::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(writer.qos.m_publishMode.kind, eprosima::fastrtps::SYNCHRONOUS_PUBLISH_MODE);
  EXPECT_EQ(writer.times.heartbeatPeriod.seconds, 0);
  EXPECT_EQ(writer.times.heartbeatPeriod.nanosec, 50000000u);
  eprosima::fastrtps::SubscriberAttributes reader;
  ASSERT_EQ(XMLProfileManager::fillSubscriberAttributes("tether_reliable_reader", reader, false), XMLP_ret::XML_OK);
  EXPECT_EQ(reader.qos.m_reliability.kind, eprosima::fastrtps::RELIABLE_RELIABILITY_QOS);
}

// The check above can fail: the loader refuses a damaged copy and unknown profiles.
TEST_F(TetherProfiles, LoaderRefusesADamagedFileAndUnknownProfiles) {
  std::ifstream in(profilesPath());
  std::stringstream text;
  text << in.rdbuf();
  const std::string full = text.str();
  const std::string damaged_path = testing::TempDir() + "tether_profiles_damaged.xml";
  {
    std::ofstream out(damaged_path);
    out << full.substr(0, full.size() / 2);  // cut mid-element
  }
  EXPECT_NE(fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(damaged_path),
            ReturnCode_t::RETCODE_OK);
  std::remove(damaged_path.c_str());
  fdds::DomainParticipantQos qos;
  EXPECT_NE(fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile("no_such_profile", qos),
            ReturnCode_t::RETCODE_OK);
}
